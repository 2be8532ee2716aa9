#pragma once
// Loading a scan given on the command line: a point cloud as is, a mesh sampled to points.
#include <string>

#include "engine/core/point_cloud.h"
#include "engine/io/ply.h"

namespace rescan::cli {

struct ScanInput {
  PointCloud cloud;
  io::PlyHeader header;
  bool sampled_from_mesh = false;
};

// Reads `path`; a file with faces is sampled at `mesh_density` points per m^2 (labels from the nearest
// vertex). Throws IoError naming the file.
ScanInput loadScan(const std::string& path, bool z_up, double mesh_density = 10000.0);

}  // namespace rescan::cli
