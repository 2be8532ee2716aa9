# LeakSanitizer is off for these binaries: since they share one Vulkan context (tests/support/gpu_context.h),
# ASan reports 128 bytes leaked from an already unloaded module (lavapipe) after every test passed; the
# same exemption as the graphics tests (cmake/RescanModules.cmake). To be traced and removed.
rescan_test_folder(DEPS rescan_propose rescan_synth rescan_store rescan_io NO_LEAK_CHECK "^test_propose$")
