rescan_test(test_spatial
  SOURCES test_ray_caster.cpp
  DEPS rescan_spatial)
