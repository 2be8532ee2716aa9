rescan_test(test_cli SOURCES test_cli.cpp DEPS rescan_store rescan_io nlohmann_json::nlohmann_json)
target_compile_definitions(test_cli PRIVATE RESCAN_BINARY="$<TARGET_FILE:rescan>")
add_dependencies(test_cli rescan)
