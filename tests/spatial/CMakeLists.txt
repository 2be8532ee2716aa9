rescan_test(test_spatial
  SOURCES test_ray_caster.cpp test_nearest_index.cpp
  DEPS rescan_spatial)
