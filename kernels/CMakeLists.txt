# rescan_kernels: host side of the compute kernels, one folder per stage they serve (propose/: pose
# scoring and ICP over the scan's nearest field). Each kernel is a triple: shaders/<name>.comp,
# kernels/<stage>/<name>_gpu.cpp (host wrapper) and kernels/<stage>/<name>_cpu.cpp (CPU reference),
# declared once in kernels/<stage>/<name>.h and tested against each other (tests/kernels).
rescan_glob_library(rescan_kernels
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*/*.cpp
  DEPS rescan_gpu rescan_points rescan_core
  PRIVATE_DEPS rescan_shaders TBB::tbb)
