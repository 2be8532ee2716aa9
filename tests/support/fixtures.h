#pragma once
// Analytic fixtures for tests, built in code with seeded randomness.
#include <gtest/gtest.h>

#include <cstdint>
#include <exception>
#include <filesystem>
#include <string>
#include <utility>

#include "engine/core/error.h"
#include "engine/core/mesh.h"
#include "engine/core/point_cloud.h"

namespace rescan::fixtures {

// A fresh, empty folder for one test (under $RESCAN_TEST_TMP or the system temp folder), named after
// the running test. Removed again when the test passes; a failed test keeps it for inspection (until
// the next run with the same name).
std::filesystem::path freshDir(const std::string& tag = "");

// As freshDir, for data that a function-local static shares between the tests of one binary: removed
// when the whole program has passed, not when the test that first made it ends.
std::filesystem::path sharedDir(const std::string& tag);

// Points on the surface of an axis-aligned box [min, max], on a regular grid of `spacing` metres per
// face, with outward normals. Labels set when class_id >= 0 / instance >= kNoInstance given.
PointCloud boxSurface(const Vec3f& min, const Vec3f& max, float spacing, std::int32_t class_id = -1,
                      std::int32_t instance = kNoInstance);

// A square floor at y = 0 from -half to +half metres in x and z, a point every `spacing` metres (the
// last row short of +half), normals up.
PointCloud floorGrid(float half = 3.f, float spacing = 0.05f);

// A closed box mesh (12 triangles, outward winding).
TriangleMesh boxMesh(const Vec3f& min, const Vec3f& max);

// `n` points uniformly in [lo, hi]^3 with every attribute set (normals unit, colours, radius,
// classes in 0..40, instances in {kNoInstance, 0..49}). Deterministic for the seed.
PointCloud randomCloud(std::size_t n, std::uint64_t seed, float lo = -2.f, float hi = 2.f);

// An asymmetric object on the floor (object frame, y up): a seat box [-.22,.22]x[0,.45]x[-.22,.22] and a
// back [-.22,.22]x[.45,.9]x[.17,.22], sampled every `spacing` metres, with only the faces a scan can see
// (no bottom, no faces between seat and back) and one copy (one normal) of every edge sample.
PointCloud seatAndBack(float spacing);

// A small segmented room: floor (class 2), four walls (class 1), and two chairs (class 5, boxes) and a
// table (class 7), each with its own instance id (walls 0..3, floor 4, table 5, chairs 6, 7).
PointCloud segmentedRoom(float spacing = 0.05f);

// Runs `f`, expects it to throw `E` (named `name` in failures), and returns the message (a test failure
// otherwise).
template <typename E, typename F>
std::string messageOf(F&& f, const char* name) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected " << name << ", got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected " << name << ", nothing thrown";
  return {};
}
template <typename F>
std::string ioErrorOf(F&& f) { return messageOf<IoError>(std::forward<F>(f), "IoError"); }
template <typename F>
std::string invalidArgumentOf(F&& f) { return messageOf<InvalidArgument>(std::forward<F>(f), "InvalidArgument"); }

inline bool startsWith(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }
inline bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

}  // namespace rescan::fixtures
