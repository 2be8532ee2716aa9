// PNG through stb: libstb (Debian) already contains the implementations, so no *_IMPLEMENTATION here.
#include "render/png.h"

#include <stb_image.h>
#include <stb_image_write.h>

#include <string>

#include "engine/core/error.h"
#include "engine/core/fs.h"

namespace rescan::render {
namespace {
void appendBytes(void* context, void* data, int size) {
  auto* out = static_cast<std::string*>(context);
  out->append(static_cast<const char*>(data), static_cast<std::size_t>(size));
}
}  // namespace

std::string encodePng(const Image& image) {
  if (image.empty() || image.rgba.size() != static_cast<std::size_t>(image.width) * static_cast<std::size_t>(image.height) * 4)
    throw InvalidArgument("encodePng: image " + std::to_string(image.width) + "x" + std::to_string(image.height) +
                          " with " + std::to_string(image.rgba.size()) + " bytes is empty or inconsistent");
  std::string out;
  const int ok = stbi_write_png_to_func(&appendBytes, &out, image.width, image.height, 4, image.rgba.data(),
                                        image.width * 4);
  if (ok == 0) throw InvalidArgument("encodePng: stb_image_write failed");
  return out;
}

void writePng(const Image& image, const std::filesystem::path& path) {
  const std::string bytes = encodePng(image);
  fs::writeFileAtomic(path, bytes);
}

Image decodePng(const std::string& bytes, const std::string& what) {
  if (bytes.size() > static_cast<std::size_t>(1) << 30) throw IoError(what + ": PNG larger than 1 GiB");
  int w = 0, h = 0, channels = 0;
  stbi_uc* data = stbi_load_from_memory(reinterpret_cast<const stbi_uc*>(bytes.data()), static_cast<int>(bytes.size()),
                                        &w, &h, &channels, 4);
  if (data == nullptr) {
    const char* why = stbi_failure_reason();
    throw IoError(what + ": cannot decode PNG (" + (why ? why : "unknown reason") + ")");
  }
  Image im;
  im.width = w;
  im.height = h;
  im.rgba.assign(data, data + static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4);
  stbi_image_free(data);
  return im;
}

Image readPng(const std::filesystem::path& path) { return decodePng(fs::readFile(path), path.string()); }

}  // namespace rescan::render
