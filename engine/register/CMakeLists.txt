# rescan_register: registration of a later scan to the model's frame (gravity from the floor, yaw and floor
# translation from the walls, scored and refined with the propose kernels on static structure).
rescan_glob_library(rescan_register
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_arrange rescan_kernels rescan_vdb_field rescan_points rescan_core
  PRIVATE_DEPS TBB::tbb)
