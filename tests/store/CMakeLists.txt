rescan_test(test_store
  SOURCES test_dataset.cpp test_model_store.cpp test_init_model.cpp
  DEPS rescan_store)
