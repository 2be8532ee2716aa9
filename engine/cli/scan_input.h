#pragma once
// Loading a scan given on the command line: a point cloud as is, a mesh sampled to points, in the units and
// up axis the options say, checked to be a room (points/room_check.h) before anything else sees it.
#include <CLI/CLI.hpp>

#include <string>

#include "engine/core/point_cloud.h"
#include "engine/io/ply.h"

namespace rescan::cli {

// --up and --scale, shared by every command that reads scan files (outputs are written in the same frame).
struct ScanOptions {
  std::string up = "y";  // y (Rescan) or z (ScanNet, 3RScan)
  double scale = 1.0;    // metres per file unit (0.001 for a file in millimetres)
  bool zUp() const;      // parseZUp(up)
  io::ScanFrame frame() const;
  // " up=z scale=0.001" for what differs from Y-up metres, "" otherwise: appended to the pipeline's options
  // text of step records, so a run resumed in another frame is refused.
  std::string optionsText() const;
};
void addScanOptions(CLI::App* cmd, ScanOptions& o);

struct ScanInput {
  PointCloud cloud;
  io::PlyHeader header;
  bool sampled_from_mesh = false;
  TriangleMesh mesh;              // the file's mesh in the engine's frame, when sampled_from_mesh (else empty)
  io::PlyLabelNames label_names;  // the file's class and instance property names ("" where it has none)
  std::string room_problem;  // what points::checkRoom found (only when loadScan was asked not to throw)
};

// Reads `path`, rotates it to Y-up and scales it to metres (positions and radii); a file with faces is
// sampled at `mesh_density` points per m^2 (labels from the nearest vertex). Throws IoError naming the
// file, also when the result does not look like a room in metres (unless `check_room` is false: then
// the problem is in room_problem).
ScanInput loadScan(const std::string& path, const ScanOptions& options, double mesh_density = 10000.0,
                   bool check_room = true);
// Any labelled cloud read with the same options (e.g. a previous segmented scan): rotated and scaled; of a
// labelled mesh (a prediction on a mesh scan's vertices), its vertices.
PointCloud loadLabelledCloud(const std::string& path, const ScanOptions& options);

}  // namespace rescan::cli
