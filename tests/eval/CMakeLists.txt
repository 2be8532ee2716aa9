rescan_test(test_eval
  SOURCES test_metrics.cpp test_evaluate.cpp test_export.cpp test_baseline.cpp
  DEPS rescan_eval)
