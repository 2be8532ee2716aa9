#pragma once
// PNG encoding and decoding of Image (stb_image_write / stb_image, implementations from libstb). CPU only.
#include <filesystem>
#include <string>

#include "render/image.h"

namespace rescan::render {

// The PNG bytes of `image` (RGBA, 8 bits). Same image, same bytes. Throws InvalidArgument for an empty
// or inconsistent image.
std::string encodePng(const Image& image);

// Writes `image` to `path` atomically (temporary file, then rename: fs::writeFileAtomic); parent folders
// are created. Throws IoError naming the path.
void writePng(const Image& image, const std::filesystem::path& path);

// Decodes PNG bytes (any channel count, converted to RGBA8). Throws IoError naming `what`.
Image decodePng(const std::string& bytes, const std::string& what = "png");
// Reads a PNG file. Throws IoError naming the path.
Image readPng(const std::filesystem::path& path);

}  // namespace rescan::render
