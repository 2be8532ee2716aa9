# Offscreen Vulkan renderer to PNG (issue 8). Empty so far.
