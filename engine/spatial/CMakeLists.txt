# rescan_spatial: ray and (later) nearest-point queries on triangle meshes. The only module that includes
# Embree headers, and only in its .cpp files; Embree and TBB are linked PRIVATE.
rescan_library(rescan_spatial
  SOURCES ray_caster.cpp nearest_index.cpp
  DEPS rescan_core
  PRIVATE_DEPS embree TBB::tbb)
