# rescan_eval: the paper's metrics (metrics.cpp: pure functions over label arrays, core only), dataset
# evaluation and the ScanNet-layout export (evaluate.cpp, export.cpp: io + store), and the no-motion
# baseline (baseline.cpp: points::GridIndex).
rescan_library(rescan_eval
  SOURCES metrics.cpp changes.cpp evaluate.cpp export.cpp baseline.cpp
  DEPS rescan_core rescan_store rescan_io rescan_points nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb)
