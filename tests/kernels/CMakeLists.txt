# LeakSanitizer is off for these binaries: since they share one Vulkan context (tests/support/gpu_context.h),
# ASan reports 128 bytes leaked from an already unloaded module (lavapipe) after every test passed; the
# same exemption as the graphics tests (cmake/RescanModules.cmake). To be traced and removed.
rescan_test_folder(DEPS rescan_kernels rescan_vdb_field rescan_points LABELS gpu NO_LEAK_CHECK "^test_(score_poses|icp_step)$")
