// libFuzzer target for the PLY reader: any input must either parse or throw rescan::Error; crashes, hangs,
// sanitizer reports and other exception types are findings. Build and run: see fuzz/README.md.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/core/error.h"
#include "engine/io/ply.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  for (const bool z_up : {false, true}) {
    try {
      rescan::io::PlyReadParams params;
      params.frame.z_up = z_up;
      const rescan::io::PlyData d = rescan::io::parsePly(bytes, "fuzz.ply", params);
      // A parsed mesh must be internally consistent (face indices in range, attribute sizes equal).
      d.mesh.validate("fuzz");
      // And what was read must serialise and read back.
      (void)rescan::io::parsePly(rescan::io::serializePly(d.mesh), "fuzz-roundtrip.ply");
    } catch (const rescan::Error&) {
    }
  }
  return 0;
}
