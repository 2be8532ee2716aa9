#include "engine/cli/scan_input.h"

#include <cmath>
#include <cstdio>

#include "engine/cli/commands.h"
#include "engine/core/error.h"
#include "engine/core/log.h"
#include "engine/points/room_check.h"
#include "engine/pipeline/scene_run.h"

namespace rescan::cli {

bool ScanOptions::zUp() const { return parseZUp(up); }

io::ScanFrame ScanOptions::frame() const { return {.z_up = zUp(), .scale = scale}; }

std::string ScanOptions::optionsText() const {
  std::string t;
  if (zUp()) t += " up=z";
  if (scale != 1.0) {
    char buf[40];
    std::snprintf(buf, sizeof buf, " scale=%.17g", scale);
    t += buf;
  }
  return t;
}

void addScanOptions(CLI::App* cmd, ScanOptions& o) {
  cmd->add_option("--up", o.up, "Up axis of the input files: y (Rescan) or z (ScanNet, 3RScan)")
      ->check(CLI::IsMember({"y", "Y", "z", "Z"}))
      ->capture_default_str();
  cmd->add_option("--scale", o.scale, "Metres per file unit (0.001 for a file in millimetres, 0.01 in centimetres)")
      ->check(CLI::Range(1e-9, 1e9))
      ->capture_default_str();
}

ScanInput loadScan(const std::string& path, const ScanOptions& options, double mesh_density, bool check_room) {
  io::PlyData data = io::readPly(path, {.frame = options.frame()});
  ScanInput in;
  in.header = std::move(data.header);
  in.label_names = data.label_names;
  if (data.has_faces()) {
    in.cloud = pipeline::sampleScanMesh(data.mesh, mesh_density, path);
    in.sampled_from_mesh = true;
    in.mesh = std::move(data.mesh);
  } else {
    in.cloud = std::move(data.mesh.vertices);
  }
  const points::RoomCheck room = points::checkRoom(in.cloud);
  if (!room.ok) {
    if (check_room) throw IoError(path + ": " + room.problem);
    in.room_problem = room.problem;
  }
  return in;
}

PointCloud loadLabelledCloud(const std::string& path, const ScanOptions& options) {
  return io::readVertices(path, {.frame = options.frame(), .require_labels = true});
}

}  // namespace rescan::cli
