# rescan_synth: the synthetic rescan benchmark (furniture, rooms, motion, simulated handheld scans, dataset).
rescan_library(rescan_synth
  SOURCES furniture.cpp layout.cpp motion.cpp scene.cpp scanner.cpp dataset_writer.cpp scan_stats.cpp
  DEPS rescan_core rescan_spatial
  PRIVATE_DEPS rescan_points rescan_io TBB::tbb nlohmann_json::nlohmann_json)
