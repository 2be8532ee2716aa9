# rescan_kernels: host side of the compute kernels. Each kernel is a triple: shaders/<name>.comp,
# kernels/<name>_gpu.cpp (host wrapper) and kernels/<name>_cpu.cpp (CPU reference), declared once in
# kernels/<name>.h and tested against each other (tests/kernels).
rescan_glob_library(rescan_kernels
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_gpu rescan_points rescan_core
  PRIVATE_DEPS rescan_shaders TBB::tbb)
