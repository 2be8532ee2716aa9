# rescan_propose: pose proposal (Rescan section 3.3): grid search coarse to fine, NMS, ICP, re-score.
rescan_glob_library(rescan_propose
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_kernels rescan_vdb_field rescan_store rescan_points rescan_core
  PRIVATE_DEPS TBB::tbb nlohmann_json::nlohmann_json)
