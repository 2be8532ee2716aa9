#include "engine/cli/scan_input.h"

#include <cmath>

#include "engine/cli/commands.h"
#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/room_check.h"
#include "engine/points/sampling.h"

namespace rescan::cli {
namespace {

void scaleCloud(PointCloud& c, double scale) {
  if (scale == 1.0) return;
  const float s = static_cast<float>(scale);
  for (auto& p : c.positions) p *= s;
  for (auto& r : c.radius) r *= s;
}

}  // namespace

bool ScanOptions::zUp() const { return parseZUp(up); }

void addScanOptions(CLI::App* cmd, ScanOptions& o) {
  cmd->add_option("--up", o.up, "Up axis of the input files: y (Rescan) or z (ScanNet, 3RScan)")
      ->check(CLI::IsMember({"y", "Y", "z", "Z"}))
      ->capture_default_str();
  cmd->add_option("--scale", o.scale, "Metres per file unit (0.001 for a file in millimetres, 0.01 in centimetres)")
      ->check(CLI::Range(1e-9, 1e9))
      ->capture_default_str();
}

ScanInput loadScan(const std::string& path, const ScanOptions& options, double mesh_density, bool check_room) {
  io::PlyReadParams params;
  params.z_up = options.zUp();
  io::PlyData data = io::readPly(path, params);
  ScanInput in;
  in.header = std::move(data.header);
  if (data.has_faces()) {
    for (auto& p : data.mesh.vertices.positions) p *= static_cast<float>(options.scale);
    // Units first: sampling a mesh in millimetres at a density per m^2 would make a million times the points.
    const points::RoomCheck room = points::checkRoom(data.mesh.vertices, {.check_up = false});
    if (!room.ok) throw IoError(path + ": " + room.problem);
    points::MeshSampleParams sp;
    sp.density = mesh_density;
    in.cloud = points::sampleMesh(data.mesh, sp);
    in.sampled_from_mesh = true;
    log::info(path, ": mesh with ", data.mesh.faces.size(), " faces sampled to ", in.cloud.size(), " points");
  } else {
    in.cloud = std::move(data.mesh.vertices);
    scaleCloud(in.cloud, options.scale);
  }
  const points::RoomCheck room = points::checkRoom(in.cloud);
  if (!room.ok) {
    if (check_room) throw IoError(path + ": " + room.problem);
    in.room_problem = room.problem;
  }
  return in;
}

PointCloud loadLabelledCloud(const std::string& path, const ScanOptions& options) {
  PointCloud c = io::readPointCloud(path, {.z_up = options.zUp(), .require_labels = true});
  scaleCloud(c, options.scale);
  return c;
}

}  // namespace rescan::cli
