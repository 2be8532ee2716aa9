// How well normals estimated for a scan without them agree with the scanner's: for each PLY file given
// (scans that carry normals, e.g. a synthetic dataset's gt_segmentation/*.ply), the normals are dropped,
// estimated again (points::estimateNormals, as runStep does for a scan without normals) and compared with
// the file's. Prints one row per file: points, the share oriented the same way (dot > 0), the share within
// 30 degrees of the file's normal up to sign (the PCA fit alone), and seconds.
//   bench_normals <scan.ply> [<scan.ply> ...]
// Not a timing benchmark: a plain program beside the others (it defines its own main).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "engine/core/error.h"
#include "engine/io/ply.h"
#include "engine/points/normals.h"

int main(int argc, char** argv) {
  using namespace rescan;
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_normals <scan.ply> [<scan.ply> ...]\n");
    return 2;
  }
  points::NormalParams params;
  int first = 1;
  if (std::string(argv[1]) == "--no-open-side") params.open_side = false, ++first;
  if (argc > first + 1 && std::string(argv[first]) == "--reach") params.open_reach = std::stof(argv[first + 1]), first += 2;
  if (argc > first + 1 && std::string(argv[first]) == "--margin") params.open_margin = std::stof(argv[first + 1]), first += 2;
  std::printf("%-60s %9s %10s %10s %8s\n", "scan", "points", "oriented", "fit<30deg", "seconds");
  for (int a = first; a < argc; ++a) {
    try {
      const PointCloud given = io::readPointCloud(argv[a]);
      if (!given.hasNormals()) {
        std::printf("%-60s has no normals to compare with\n", argv[a]);
        continue;
      }
      PointCloud c = given;
      c.normals.clear();
      const auto t0 = std::chrono::steady_clock::now();
      points::estimateNormals(c, params);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::size_t same = 0, fit = 0;
      const double cos30 = std::cos(30.0 * 3.14159265358979 / 180.0);
      for (std::size_t i = 0; i < c.size(); ++i) {
        const double d = static_cast<double>(c.normals[i].dot(given.normals[i]));
        same += d > 0.0;
        fit += std::abs(d) > cos30;
      }
      std::size_t wrong_h = 0, wrong_static = 0, wrong_other = 0, wrong_down = 0;
      for (std::size_t i = 0; i < c.size(); ++i) {
        if (c.normals[i].dot(given.normals[i]) > 0.f) continue;
        if (std::abs(c.normals[i].y()) > 0.8f) { ++wrong_h; wrong_down += given.normals[i].y() < 0.f; }
        else if (given.hasClasses() && given.class_id[i] <= 2) ++wrong_static;
        else ++wrong_other;
      }
      std::fprintf(stderr, "wrong: horizontal %zu (truth down %zu), wall/floor %zu, other %zu\n", wrong_h, wrong_down, wrong_static, wrong_other);
      const double n = static_cast<double>(c.size());
      std::printf("%-60s %9zu %10.4f %10.4f %8.2f\n", argv[a], c.size(), static_cast<double>(same) / n,
                  static_cast<double>(fit) / n, s);
    } catch (const Error& e) {
      std::printf("%-60s error: %s\n", argv[a], e.what());
    }
  }
  return 0;
}
