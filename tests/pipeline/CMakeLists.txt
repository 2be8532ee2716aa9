rescan_test_folder(DEPS rescan_pipeline rescan_synth rescan_eval rescan_io rescan_store nlohmann_json::nlohmann_json
                   NO_LEAK_CHECK "^test_scene_pictures$")
