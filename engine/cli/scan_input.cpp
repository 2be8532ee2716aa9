#include "engine/cli/scan_input.h"

#include "engine/core/log.h"
#include "engine/points/sampling.h"

namespace rescan::cli {

ScanInput loadScan(const std::string& path, bool z_up, double mesh_density) {
  io::PlyReadParams params;
  params.z_up = z_up;
  io::PlyData data = io::readPly(path, params);
  ScanInput in;
  in.header = std::move(data.header);
  if (data.has_faces()) {
    points::MeshSampleParams sp;
    sp.density = mesh_density;
    in.cloud = points::sampleMesh(data.mesh, sp);
    in.sampled_from_mesh = true;
    log::info(path, ": mesh with ", data.mesh.faces.size(), " faces sampled to ", in.cloud.size(), " points");
  } else {
    in.cloud = std::move(data.mesh.vertices);
  }
  return in;
}

}  // namespace rescan::cli
