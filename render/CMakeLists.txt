# rescan_render: offscreen Vulkan rendering of clouds and meshes to PNG, text with stb_truetype,
# contact sheets (docs/render.md).
rescan_glob_library(rescan_render
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_gpu rescan_core
  PRIVATE_DEPS rescan_shaders PkgConfig::STB TBB::tbb)
