rescan_test(test_store
  SOURCES test_dataset.cpp test_model_store.cpp test_init_model.cpp test_output_folder.cpp
  DEPS rescan_store)
