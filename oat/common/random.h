#pragma once

/// Portable random streams. std::normal_distribution and friends differ between standard
/// libraries, so a seeded run would not give the same numbers everywhere; these are written
/// out here (std::mt19937_64 itself is fully specified by the standard). Independent streams
/// of one run are derived from its seed with DeriveSeed, so adding a stream never shifts
/// the numbers of another.
///
///     oat::Random imu_rng(oat::DeriveSeed(seed, "imu"));
///     const double n = imu_rng.Gaussian();

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <string_view>

namespace oat {

/// SplitMix64 finaliser: a well-mixed 64-bit function of its input.
constexpr std::uint64_t MixBits(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

/// The seed of the stream named `stream` within a run seeded `seed` (FNV-1a of the name,
/// mixed with the seed).
constexpr std::uint64_t DeriveSeed(std::uint64_t seed, std::string_view stream) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : stream) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ull;
  return MixBits(seed ^ MixBits(h));
}

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1), 53 random bits.
  double Uniform01() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }

  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }

  /// Uniform integer in [0, n), n > 0 (rejection sampling, no modulo bias).
  std::uint64_t UniformIndex(std::uint64_t n) {
    const std::uint64_t limit = ~std::uint64_t{0} - (~std::uint64_t{0} % n);
    std::uint64_t x = engine_();
    while (x >= limit) x = engine_();
    return x % n;
  }

  /// Standard normal, by the Marsaglia polar method (one value cached).
  double Gaussian() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = 0.0, v = 0.0, s = 0.0;
    do {
      u = 2.0 * Uniform01() - 1.0;
      v = 2.0 * Uniform01() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double scale = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * scale;
    has_spare_ = true;
    return u * scale;
  }

  /// A vector of independent standard normals.
  template <int N>
  Eigen::Matrix<double, N, 1> Gaussian() {
    Eigen::Matrix<double, N, 1> x;
    for (int i = 0; i < N; ++i) x[i] = Gaussian();
    return x;
  }

 private:
  std::mt19937_64 engine_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace oat
