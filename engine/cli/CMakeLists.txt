add_library(rescan_cli_commands STATIC scan_input.cpp cmd_info.cpp cmd_init.cpp cmd_eval.cpp cmd_baseline.cpp cmd_synth.cpp)
target_include_directories(rescan_cli_commands PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(rescan_cli_commands PUBLIC rescan_eval rescan_store rescan_io rescan_points rescan_synth CLI11::CLI11
                      PRIVATE nlohmann_json::nlohmann_json)
rescan_warnings(rescan_cli_commands)

add_executable(rescan main.cpp)
target_link_libraries(rescan PRIVATE rescan_cli_commands TBB::tbb)
rescan_warnings(rescan)
# The binary lands at the top of the build folder: build/rescan.
set_target_properties(rescan PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
