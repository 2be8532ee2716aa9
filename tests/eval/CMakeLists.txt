rescan_test(test_eval
  SOURCES test_metrics.cpp test_changes.cpp test_evaluate.cpp test_export.cpp test_baseline.cpp test_baseline_synth.cpp
  DEPS rescan_eval rescan_synth)
