# libFuzzer targets (RESCAN_BUILD_FUZZ=ON, clang only). See fuzz/README.md for the commands.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "RESCAN_BUILD_FUZZ needs clang (CC=clang CXX=clang++)")
endif()

# The reader's sources are compiled into the fuzzer itself, so they get coverage instrumentation and the
# sanitizers, while the rescan_io library (and everything else in this build) stays uninstrumented.
get_target_property(rescan_io_sources rescan_io SOURCES)
get_target_property(rescan_io_dir rescan_io SOURCE_DIR)
list(TRANSFORM rescan_io_sources PREPEND "${rescan_io_dir}/")

add_executable(fuzz_ply fuzz_ply.cpp ${rescan_io_sources})
target_include_directories(fuzz_ply PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(fuzz_ply PRIVATE rescan_core)
target_compile_options(fuzz_ply PRIVATE -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -g -O1)
target_link_options(fuzz_ply PRIVATE -fsanitize=fuzzer,address,undefined)
rescan_warnings(fuzz_ply)
