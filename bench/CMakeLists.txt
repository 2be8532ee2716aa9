# Google Benchmark executables, one per hot path; not registered with ctest, except that gpu_check.sh (the
# check for a machine with a GPU) runs in its --quick form on whatever Vulkan device there is, so it cannot rot.
# Each bench_<name>.cpp becomes the executable bench_<name>, linked against every engine library.
file(GLOB RESCAN_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
set(RESCAN_BENCH_LIBS rescan_core)
foreach(lib rescan_points rescan_io rescan_store rescan_spatial rescan_eval rescan_synth rescan_gpu rescan_kernels
            rescan_vdb_field rescan_vdb_surface rescan_vdb rescan_render rescan_propose rescan_arrange rescan_transfer rescan_pipeline
            rescan_shaders)
  if(TARGET ${lib})
    list(APPEND RESCAN_BENCH_LIBS ${lib})
  endif()
endforeach()
foreach(src ${RESCAN_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${RESCAN_BENCH_LIBS} benchmark::benchmark benchmark::benchmark_main)
  rescan_warnings(${name})
endforeach()

add_test(NAME BenchGpuCheck COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gpu_check.sh --quick ${CMAKE_BINARY_DIR}/gpu_check)
set_tests_properties(BenchGpuCheck PROPERTIES ENVIRONMENT "RESCAN_BUILD=${CMAKE_BINARY_DIR}" TIMEOUT 900)
