# OpenVDB grids. The only place that includes OpenVDB headers, and only in .cpp files; OpenVDB and TBB are
# linked PRIVATE and every header speaks core types. Three libraries so each stage links only what it uses:
#   rescan_vdb_field    nearest_field*.cpp   nearest scan point + normal near the surface (pose scoring, ICP)
#   rescan_vdb_surface  surface*.cpp         oriented points -> signed distance -> mean surface (fusion)
#   rescan_vdb          everything else      occupancy, coverage and intersection (arrangement terms)
rescan_glob_library(rescan_vdb_field
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/nearest_field*.cpp
  DEPS rescan_core rescan_points PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
rescan_glob_library(rescan_vdb_surface
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/surface*.cpp
  DEPS rescan_core rescan_points PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
rescan_glob_library(rescan_vdb
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp EXCLUDE "/(nearest_field|surface)[^/]*\\.cpp$"
  DEPS rescan_core rescan_points PRIVATE_DEPS OpenVDB::openvdb TBB::tbb)
