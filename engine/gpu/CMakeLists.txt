# rescan_gpu: the one RAII Vulkan context, buffers, compute pipelines and submission helpers.
# Vulkan headers appear only here, in kernels/ and in render/.
rescan_glob_library(rescan_gpu
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_core Vulkan::Vulkan)
