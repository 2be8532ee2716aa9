#pragma once
// Deterministic randomness: an explicit generator passed by reference, never global state.
// splitmix64 gives independent, reproducible streams per (seed, index), so parallel loops can draw the
// same numbers on any thread count.
#include <cstdint>
#include <cmath>
#include <random>

namespace rescan {

constexpr std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
// Stateless hash of (seed, index) to a uniform 64-bit value.
constexpr std::uint64_t hashIndex(std::uint64_t seed, std::uint64_t index) {
  return splitmix64(splitmix64(seed) ^ (index * 0xD1B54A32D192ED03ull));
}
// Uniform double in [0, 1) from a 64-bit value.
constexpr double toUnit(std::uint64_t h) { return static_cast<double>(h >> 11) * (1.0 / 9007199254740992.0); }

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(splitmix64(seed)) {}
  double uniform() { return toUnit(engine_()); }                        // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Integer in [0, n); n > 0.
  std::uint64_t index(std::uint64_t n) { return static_cast<std::uint64_t>(uniform() * static_cast<double>(n)) % n; }
  double normal(double mean = 0.0, double sigma = 1.0) {
    // Box-Muller on our own uniforms: std::normal_distribution differs between standard libraries.
    double u1 = uniform();
    if (u1 < 1e-300) u1 = 1e-300;
    const double u2 = uniform();
    return mean + sigma * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }
  std::uint64_t next() { return engine_(); }

 private:
  std::mt19937_64 engine_;
};

}  // namespace rescan
