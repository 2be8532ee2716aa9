rescan_library(rescan_points
  SOURCES cell_grid.cpp grid_index.cpp plane_fit.cpp sampling.cpp normals.cpp spacing.cpp room_check.cpp distinct.cpp colour_gain.cpp
  DEPS rescan_core
  PRIVATE_DEPS TBB::tbb)
