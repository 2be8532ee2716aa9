rescan_test_folder(DEPS rescan_render rescan_io LABELS gpu)
