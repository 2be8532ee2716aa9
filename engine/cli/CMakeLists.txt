# Every cmd_<name>.cpp registers one subcommand (declared in commands.h, added in main.cpp).
file(GLOB cli_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_*.cpp)
add_library(rescan_cli_commands STATIC scan_input.cpp eval_text.cpp pipeline_options.cpp step_text.cpp ${cli_sources})
target_include_directories(rescan_cli_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rescan_cli_commands PUBLIC rescan_eval rescan_store rescan_io rescan_points rescan_synth CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json)
foreach(lib rescan_gpu rescan_kernels rescan_render rescan_propose rescan_arrange rescan_transfer rescan_pipeline)
  if(TARGET ${lib})
    target_link_libraries(rescan_cli_commands PUBLIC ${lib})
  endif()
endforeach()
rescan_warnings(rescan_cli_commands)

add_executable(rescan main.cpp)
target_link_libraries(rescan PRIVATE rescan_cli_commands TBB::tbb)
rescan_warnings(rescan)
# The binary lands at the top of the build folder: build/rescan.
set_target_properties(rescan PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
# `cmake --install build --prefix <dir>` puts the tool at <dir>/bin/rescan (shaders are embedded; it needs
# only the shared libraries of scripts/packages.txt at run time).
include(GNUInstallDirs)
install(TARGETS rescan RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
