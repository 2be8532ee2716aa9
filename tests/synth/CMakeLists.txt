rescan_test(test_synth
  SOURCES test_furniture.cpp test_scene.cpp test_scanner.cpp test_dataset.cpp test_coverage.cpp test_cluttered.cpp
  DEPS rescan_synth rescan_spatial rescan_points rescan_io rescan_store TBB::tbb nlohmann_json::nlohmann_json)
