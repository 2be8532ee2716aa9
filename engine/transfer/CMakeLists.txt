# rescan_transfer: segmentation transfer, graph-cut smoothing, label fill, geometry fusion, model update
# (Rescan sections 3.5 and 3.6).
rescan_glob_library(rescan_transfer
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_spatial rescan_vdb_surface rescan_store rescan_points rescan_core
  PRIVATE_DEPS PkgConfig::MAXFLOW TBB::tbb)
