rescan_test(test_io SOURCES test_ply.cpp DEPS rescan_io)
target_compile_definitions(test_io PRIVATE RESCAN_IO_REGRESSIONS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/regressions")
target_compile_definitions(test_io PRIVATE RESCAN_FUZZ_CORPUS_DIR="${PROJECT_SOURCE_DIR}/fuzz/corpus/ply")
