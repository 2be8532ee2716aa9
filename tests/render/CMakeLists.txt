rescan_test_folder(DEPS rescan_render rescan_io LABELS gpu NO_LEAK_CHECK "^test_(renderer|step_pictures)$")
