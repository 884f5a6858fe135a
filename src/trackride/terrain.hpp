// Terrain for mobility studies: ISO 8608 random road profiles, generated
// deterministically from a seed (docs/RIDE.md §3).
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

namespace trackride {

/// A fully specified generator (SplitMix64) with its own uniform and normal
/// draws, so that a seed gives the same road everywhere (std::normal_distribution
/// is not specified across standard libraries).
class TerrainRandom {
 public:
  explicit TerrainRandom(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  /// Uniform in (0, 1): the top 53 bits, offset by half a unit.
  double uniform();
  /// Standard normal, Box-Muller (both values of a pair are used in turn).
  double normal();

 private:
  std::uint64_t state_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

/// G_d(n0) of ISO 8608's classes A..H at n0 = 0.1 cycles/m, m^3: the
/// geometric means of the class ranges, 16e-6 for A and four times more per
/// class (C: 256e-6).
double iso8608_class_gd_m3(char road_class);

/// The length of a course's raised-cosine fades in and out, m.
constexpr double kCourseFade_m = 5.0;

/// The raised-cosine fade of a course's ends at d_m from the nearer end: 0
/// at the end, 1 from fade_m in.
inline double course_fade(double d_m, double fade_m) {
  return fade_m > 0.0 && d_m < fade_m ? 0.5 * (1.0 - std::cos(std::numbers::pi * std::max(d_m, 0.0) / fade_m)) : 1.0;
}

struct Iso8608Spec {
  double gd_n0_m3 = 256e-6;   ///< G_d(n0), m^3 (n0 = 0.1 cycles/m)
  double waviness = 2.0;      ///< w: G_d(n) = G_d(n0) (n / n0)^-w
  std::uint64_t seed = 1;
  double length_m = 500.0;    ///< of the rough stretch
  double start_m = 0.0;       ///< flat before it
  /// The spatial band generated, cycles/m (ISO 8608's: 0.011 to 2.83).
  double n_low_per_m = 0.011, n_high_per_m = 2.83;
  double spacing_m = 0.05;    ///< profile points
  double fade_m = kCourseFade_m;  ///< raised-cosine fade in and out (course_fade)
  /// Gaussian amplitudes (a random road: its periodogram scatters about
  /// G_d), or each bin's amplitude fixed at its PSD with a random phase (a
  /// course: its periodogram is G_d, as Chrono's simplePSD.m makes them).
  bool random_amplitudes = true;
  /// Set by a signal: the generation stops (Interrupted) within a few ms.
  const std::atomic<int>* stop = nullptr;
};

/// Heights y_k at x_k = start_m + k spacing_m, k = 0..length_m / spacing_m:
/// a Gaussian process with one-sided PSD G_d on [n_low, n_high] (each
/// frequency n_k = k dn of the grid, dn = 1 / its length, gets independent
/// normal cosine and sine amplitudes whose variance is the integral of G_d
/// over [n_k - dn/2, n_k + dn/2] within the band; or, without
/// random_amplitudes, the amplitude sqrt(2 that integral) at a uniformly
/// random phase), faded in and out over
/// fade_m, zero at both ends. The inverse DFT is kissfft's where the length
/// has only small prime factors, else Bluestein's (the same transform through
/// power-of-2 FFTs): every length up to 1e7 points takes about a second.
/// Throws std::invalid_argument for bad values, Interrupted once *stop is set.
void iso8608_profile(const Iso8608Spec& spec, std::vector<double>& x_m, std::vector<double>& y_m);

/// The integral of G_d over [from, to] within the band, m^2.
double iso8608_band_variance_m2(const Iso8608Spec& spec, double from_per_m, double to_per_m);
/// The RMS height of the band, sqrt(integral of G_d over [n_low, n_high]), m.
double iso8608_rms_m(const Iso8608Spec& spec);

/// RMS-roughness courses as mobility studies rate them (docs/RIDE.md §3):
/// waves of 0.3 to 10 m (0.1 to 3.33 cycles/m) with a -2 spectral slope,
/// the heights of the full-amplitude stretch scaled so that their RMS is
/// exactly the course's rating. The band and slope are those of the
/// generator of Chrono's RMS courses (Serban and Gericke, simplePSD.m) and
/// Bylsma's (TACOM 1999); the short end is also EDCS's definition of terrain
/// roughness RMS (elevations at about 0.3 m after removing the trend).
constexpr double kRmsCourseShortestWave_m = 0.3, kRmsCourseLongestWave_m = 10.0;

/// The spectral shape of an RMS course's band of waves.
enum class RmsCourseSpectrum {
  /// A -2 slope throughout (Chrono's simplePSD.m, Bylsma's TACOM courses).
  kMinus2,
  /// The octave-band RMS of the Keweenaw Research Center's RMS lane designs
  /// (docs/RIDE.md §3, where the table and its source are), interpolated by the
  /// course's rating between the 1.0, 1.5, 2.0, 3.0 and 4.0 in lanes (the
  /// nearest lane's shape outside them), with a -2 slope within each octave.
  /// The rougher lanes hold far less short-wave roughness than a -2 course
  /// of the same rating. Defined for waves of 0.3 to 38.4 m.
  kKrc,
};

/// The KRC lanes' octaves: waves from kKrcShortestWave_m to kKrcShortestWave_m 2^7.
constexpr double kKrcShortestWave_m = 0.3, kKrcLongestWave_m = 38.4;

/// The share of the variance in each of the KRC shape's seven octaves of
/// wavelength (0.3-0.6 m first) at a rating (in); the shares sum to 1.
std::array<double, 7> krc_octave_shares(double rating_in);

/// An RMS course: its rating, seed and extent, and the band of waves it holds.
struct RmsCourseSpec {
  double rms_m = 0.0254;  ///< the rating: RMS of the heights of the full-amplitude stretch, m
  std::uint64_t seed = 1;
  double length_m = 300.0;  ///< at least 2 fades (5 m each) and one longest wave
  double start_m = 0.0;
  double shortest_wave_m = kRmsCourseShortestWave_m, longest_wave_m = kRmsCourseLongestWave_m;
  const std::atomic<int>* stop = nullptr;  ///< as Iso8608Spec's
  /// kKrc needs the band within kKrcShortestWave_m..kKrcLongestWave_m.
  RmsCourseSpectrum spectrum = RmsCourseSpectrum::kMinus2;
};

/// The profile of an RMS course, faded in and out like iso8608_profile (its
/// spectrum's shape on [1/longest, 1/shortest] cycles/m); the RMS of y over
/// [start + fade, start + length - fade] is rms_m to rounding. Throws
/// std::invalid_argument for bad values.
void rms_course_profile(const RmsCourseSpec& course, std::vector<double>& x_m, std::vector<double>& y_m);

}  // namespace trackride
