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
  std::printf("%-60s %9s %10s %10s %8s\n", "scan", "points", "oriented", "fit<30deg", "seconds");
  for (int a = 1; a < argc; ++a) {
    try {
      const PointCloud given = io::readPointCloud(argv[a]);
      if (!given.hasNormals()) {
        std::printf("%-60s has no normals to compare with\n", argv[a]);
        continue;
      }
      PointCloud c = given;
      c.normals.clear();
      const auto t0 = std::chrono::steady_clock::now();
      points::estimateNormals(c);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      std::size_t same = 0, fit = 0;
      const double cos30 = std::cos(30.0 * 3.14159265358979 / 180.0);
      for (std::size_t i = 0; i < c.size(); ++i) {
        const double d = static_cast<double>(c.normals[i].dot(given.normals[i]));
        same += d > 0.0;
        fit += std::abs(d) > cos30;
      }
      const double n = static_cast<double>(c.size());
      std::printf("%-60s %9zu %10.4f %10.4f %8.2f\n", argv[a], c.size(), static_cast<double>(same) / n,
                  static_cast<double>(fit) / n, s);
    } catch (const Error& e) {
      std::printf("%-60s error: %s\n", argv[a], e.what());
    }
  }
  return 0;
}
