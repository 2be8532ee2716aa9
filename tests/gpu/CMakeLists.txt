rescan_test_folder(DEPS rescan_gpu rescan_shaders LABELS gpu)
