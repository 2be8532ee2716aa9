rescan_test(test_points
  SOURCES test_grid_index.cpp test_sampling.cpp test_normals.cpp test_spacing.cpp test_room_check.cpp test_distinct.cpp test_colour_gain.cpp test_plane_fit.cpp
  DEPS rescan_points TBB::tbb)
