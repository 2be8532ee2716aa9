rescan_test(test_points
  SOURCES test_grid_index.cpp test_sampling.cpp test_normals.cpp test_spacing.cpp
  DEPS rescan_points TBB::tbb)
