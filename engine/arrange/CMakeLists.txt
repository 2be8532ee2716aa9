# rescan_arrange: static structure detection, arrangement optimisation (Rescan section 3.4) and the passes
# that finish the arrangement (rescue.h, lookalikes.h, carry.h; the carry pass scores and refines with the
# propose kernels).
rescan_glob_library(rescan_arrange
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_kernels rescan_vdb rescan_points rescan_core
  PRIVATE_DEPS TBB::tbb)
