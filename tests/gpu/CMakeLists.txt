rescan_test_folder(DEPS rescan_gpu LABELS gpu)
