# rescan_arrange: static structure detection and arrangement optimisation (Rescan section 3.4).
rescan_glob_library(rescan_arrange
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_vdb rescan_points rescan_core
  PRIVATE_DEPS TBB::tbb)
