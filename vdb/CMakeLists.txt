# OpenVDB grids. The only place that includes OpenVDB headers, and only in .cpp files; OpenVDB and TBB are
# linked PRIVATE and every header speaks core types. One folder and one library per stage served, so each
# stage links only what it uses:
#   rescan_vdb_field    propose/    the scan's nearest field: nearest point + normal near the surface
#                                   (pose scoring, ICP)
#   rescan_vdb          arrange/    occupancy, coverage and intersection (arrangement terms)
#   rescan_vdb_surface  transfer/   oriented points -> signed distance -> mean surface (fusion)
rescan_glob_library(rescan_vdb_field
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/propose/*.cpp
  DEPS rescan_core rescan_points PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
rescan_glob_library(rescan_vdb_surface
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/transfer/*.cpp
  DEPS rescan_core rescan_points PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
rescan_glob_library(rescan_vdb
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/arrange/*.cpp
  DEPS rescan_core rescan_points PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
