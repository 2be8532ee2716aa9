# rescan_pipeline: the inductive step (register -> propose -> static -> arrange -> transfer -> smooth -> update) and the
# drivers over scenes and datasets. Sees the GPU only as a forward-declared gpu::Context.
rescan_glob_library(rescan_pipeline
  GLOBS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp
  DEPS rescan_propose rescan_arrange rescan_register rescan_transfer rescan_eval rescan_store rescan_points rescan_core
  PRIVATE_DEPS rescan_render rescan_gpu TBB::tbb nlohmann_json::nlohmann_json)
