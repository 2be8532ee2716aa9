// PLY read/write throughput: 1 M points in the reference layout (binary little endian), from a file and
// from memory, and 100 k points in ascii. Bytes/s counts the PLY file size.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>

#include "engine/core/fs.h"
#include "engine/core/random.h"
#include "engine/io/ply.h"

namespace {

using namespace rescan;

// Every attribute set, like a labelled scan (deterministic).
PointCloud makeCloud(std::size_t n) {
  Rng rng(42);
  PointCloud c;
  c.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    c.positions.emplace_back(rng.uniform(-5, 5), rng.uniform(0, 3), rng.uniform(-5, 5));
    c.normals.push_back(Vec3f(static_cast<float>(rng.normal()), static_cast<float>(rng.normal()), 1.f).normalized());
    c.colors.push_back({static_cast<std::uint8_t>(rng.index(256)), static_cast<std::uint8_t>(rng.index(256)),
                        static_cast<std::uint8_t>(rng.index(256))});
    c.radius.push_back(0.01f);
    c.class_id.push_back(static_cast<std::int32_t>(rng.index(41)));
    c.instance_id.push_back(static_cast<std::int32_t>(rng.index(60)) - 1);
  }
  return c;
}

const PointCloud& cloud1M() {
  static const PointCloud c = makeCloud(1'000'000);
  return c;
}

std::string benchPath(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "rescan_bench_ply";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

void BM_ReadBinary1M_File(benchmark::State& state) {
  const std::string path = benchPath("read_1m.ply");
  io::writePly(path, cloud1M());
  const auto size = static_cast<std::int64_t>(std::filesystem::file_size(path));
  for (auto _ : state) {
    PointCloud c = io::readPointCloud(path);
    benchmark::DoNotOptimize(c.positions.data());
  }
  state.SetBytesProcessed(state.iterations() * size);
}
BENCHMARK(BM_ReadBinary1M_File)->Unit(benchmark::kMillisecond);

void BM_ParseBinary1M_Memory(benchmark::State& state) {
  const std::string bytes = io::serializePly(cloud1M());
  for (auto _ : state) {
    io::PlyData d = io::parsePly(bytes, "bench.ply");
    benchmark::DoNotOptimize(d.mesh.vertices.positions.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_ParseBinary1M_Memory)->Unit(benchmark::kMillisecond);

void BM_SerializeBinary1M(benchmark::State& state) {
  std::size_t size = 0;
  for (auto _ : state) {
    std::string bytes = io::serializePly(cloud1M());
    size = bytes.size();
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(size));
}
BENCHMARK(BM_SerializeBinary1M)->Unit(benchmark::kMillisecond);

// Includes the atomic write: temporary file, fsync, rename.
void BM_WriteBinary1M_File(benchmark::State& state) {
  const std::string path = benchPath("write_1m.ply");
  for (auto _ : state) io::writePly(path, cloud1M());
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(std::filesystem::file_size(path)));
}
BENCHMARK(BM_WriteBinary1M_File)->Unit(benchmark::kMillisecond);

void BM_ParseAscii100k(benchmark::State& state) {
  static const PointCloud c = makeCloud(100'000);
  const std::string bytes = io::serializePly(c, {.format = io::PlyFormat::kAscii});
  for (auto _ : state) {
    io::PlyData d = io::parsePly(bytes, "bench.ply");
    benchmark::DoNotOptimize(d.mesh.vertices.positions.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(bytes.size()));
}
BENCHMARK(BM_ParseAscii100k)->Unit(benchmark::kMillisecond);

void BM_SerializeAscii100k(benchmark::State& state) {
  static const PointCloud c = makeCloud(100'000);
  std::size_t size = 0;
  for (auto _ : state) {
    std::string bytes = io::serializePly(c, {.format = io::PlyFormat::kAscii});
    size = bytes.size();
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetBytesProcessed(state.iterations() * static_cast<std::int64_t>(size));
}
BENCHMARK(BM_SerializeAscii100k)->Unit(benchmark::kMillisecond);

}  // namespace
