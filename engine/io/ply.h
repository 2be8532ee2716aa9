#pragma once
// PLY reading and writing (the formats: README "Formats / PLY").
// Reads ascii, binary_little_endian and binary_big_endian files, every PLY numeric type (cast on read),
// any extra elements and properties (skipped), and face lists (triangulated as fans).
// Recognised vertex properties: x y z; nx ny nz; red green blue (also r g b / diffuse_*); alpha ignored;
// radius; class: class_idx | label | NYU40; instance: instance_idx | objectId | instance.
// Instance conventions: instance_idx 1024 or negative -> kNoInstance; objectId / instance 0 -> kNoInstance
// (3RScan numbers objects from 1), other values kept.
// Every malformed file throws IoError whose message starts with the path and says what is wrong.
// Casts are range-checked, never undefined: colours must lie in 0..255 whatever their type (floats are
// truncated), class and instance values must fit int32, double coordinates must fit a float; positions,
// normals and radii must be finite. Ascii data holds one element row per line (blank lines allowed).
// Face indices must be integers in [0, vertex count); faces need at least 3 vertices.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/mesh.h"
#include "engine/core/point_cloud.h"

namespace rescan::io {

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

// The format's name as written in a PLY header ("ascii", "binary_little_endian", "binary_big_endian").
const char* formatName(PlyFormat format);

struct PlyProperty {
  std::string name;
  std::string type;        // PLY type name as written in the file (e.g. "float", "uchar", "int32")
  bool is_list = false;
  std::string count_type;  // list count type, when is_list
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  std::vector<PlyElement> elements;
  std::vector<std::string> comments;
  std::uint64_t data_offset = 0;  // bytes from file start to the first data byte
  const PlyElement* find(std::string_view element) const;
};

// How scan files on disk differ from the engine's frame (Y-up, metres): their up axis and their unit.
// Read: rotated into Y-up, then positions and radii multiplied by `scale`; write: the inverse.
struct ScanFrame {
  bool z_up = false;   // files are Z-up (ScanNet, 3RScan)
  double scale = 1.0;  // metres per file unit (0.001: a file in millimetres); finite, > 0
  bool identity() const { return !z_up && scale == 1.0; }
};

// The names of the class and instance properties of the vertex element, among the spellings the reader
// accepts (above). Writing (PlyWriteParams::label_names): the names to write, with the instance convention
// of the name (instance_idx: 1024 = no instance; objectId, instance: 0 = no instance). Reading
// (PlyData::label_names): the names the file has, empty where it has none.
struct PlyLabelNames {
  std::string class_property = "class_idx";        // class_idx | label (ScanNet) | NYU40 (3RScan)
  std::string instance_property = "instance_idx";  // instance_idx | objectId (3RScan) | instance
};
// The names `found` in a file, the engine's (class_idx, instance_idx) where it has none.
PlyLabelNames labelNamesOrDefault(const PlyLabelNames& found);

struct PlyReadParams {
  ScanFrame frame;                   // the file's up axis and unit (default: Y-up metres, as read)
  bool require_labels = false;       // throw when class or instance properties are missing
  std::uint64_t max_bytes = 1ull << 36;  // refuse larger files (64 GiB)
};

struct PlyData {
  PlyHeader header;
  TriangleMesh mesh;   // vertices always; faces when the file has a face element
  PlyLabelNames label_names{"", ""};  // the class and instance properties read ("" where absent)
  bool has_faces() const { return !mesh.faces.empty(); }
};

// Parses only the header of `bytes` (a whole file). `path` is used in error messages.
PlyHeader parsePlyHeader(std::string_view bytes, const std::string& path);
// Parses a whole PLY file held in memory.
PlyData parsePly(std::string_view bytes, const std::string& path, const PlyReadParams& params = {});
PlyData readPly(const std::string& path, const PlyReadParams& params = {});
// Convenience: the vertices of a point-cloud file. A file with faces is an error here (use readPly and
// points::sampleMesh to sample it).
PointCloud readPointCloud(const std::string& path, const PlyReadParams& params = {});
// The vertex element of any file, faces or not: the labelled points of a point cloud, or the labelled
// vertices of a mesh (a prediction written on a mesh's own vertices).
PointCloud readVertices(const std::string& path, const PlyReadParams& params = {});

struct PlyWriteParams {
  PlyFormat format = PlyFormat::kBinaryLittleEndian;
  ScanFrame frame;     // write in this frame (the inverse of reading with it)
  // Reference layout (the form of predictions, README "Formats / PLY"): float x,y,z,nx,ny,nz;
  // uchar red,green,blue; float radius; int class_idx; int instance_idx -- every field written, absent
  // attributes as zeros (class 0, instance 1024, radius 0, grey colour, zero normal). When false, only
  // present attributes.
  bool reference_layout = true;
  // Names of the class and instance properties (default: class_idx, instance_idx); either name of the
  // other spellings writes the same values under it, instances in that name's convention (objectId and
  // instance: no instance as 0). Names the reader does not recognise are refused (InvalidArgument).
  PlyLabelNames label_names;
};

// Serialises in memory. Throws InvalidArgument on an inconsistent cloud, non-finite coordinates, normals or
// radii, or an instance id the reader would not give back (negative other than kNoInstance, or the
// convention's no-instance value: 1024 for instance_idx, 0 for objectId and instance).
// Ascii floats are written in their shortest exact form, so every format round-trips bit for bit.
std::string serializePly(const TriangleMesh& mesh, const PlyWriteParams& params = {});
std::string serializePly(const PointCloud& cloud, const PlyWriteParams& params = {});
// Writes atomically (temporary file, then rename). Throws IoError naming `path`.
void writePly(const std::string& path, const PointCloud& cloud, const PlyWriteParams& params = {});
void writePly(const std::string& path, const TriangleMesh& mesh, const PlyWriteParams& params = {});

}  // namespace rescan::io
