rescan_library(rescan_store
  SOURCES dataset.cpp model_store.cpp init_model.cpp output_folder.cpp
  DEPS rescan_core rescan_io rescan_points
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
