# rescan_warnings(<target>): our warning set, applied to our own targets only (never to third-party code).
function(rescan_warnings target)
  # -Wno-missing-field-initializers: Vulkan structs use C++20 designated initialisers whose
  # omitted members are zero by definition; GCC 12 still warns about every one of them.
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wshadow -Wpedantic -Wno-missing-field-initializers)
  if(RESCAN_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# rescan_library(<name> SOURCES ... DEPS ... PRIVATE_DEPS ...): one library per module.
function(rescan_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  rescan_warnings(${name})
endfunction()

# rescan_test(<name> SOURCES ... DEPS ...): one GoogleTest binary, tests discovered by ctest.
# NO_LEAK_CHECK: under RESCAN_SANITIZE, run with LeakSanitizer off (ASan and UBSan stay on). Only for tests
# that drive the Vulkan driver's graphics path: Mesa's lavapipe leaks 112 bytes per graphics pipeline and is
# unloaded before exit, so the leak has no module to suppress by name.
function(rescan_test name)
  cmake_parse_arguments(ARG "NO_LEAK_CHECK" "" "SOURCES;DEPS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} rescan_test_support GTest::gtest GTest::gtest_main)
  rescan_warnings(${name})
  include(GoogleTest)
  set(props ENVIRONMENT "RESCAN_TEST_TMP=${CMAKE_BINARY_DIR}/test_tmp")
  if(ARG_NO_LEAK_CHECK AND RESCAN_SANITIZE)
    # A second property, not a list entry: gtest_discover_tests does not keep list separators.
    list(APPEND props ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=set:detect_leaks=0:abort_on_error=1:strict_string_checks=1")
  endif()
  if(ARG_LABELS)
    list(APPEND props LABELS "${ARG_LABELS}")
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ${props})
endfunction()
