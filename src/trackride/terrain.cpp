#include "trackride/terrain.hpp"

#include <unsupported/Eigen/FFT>

#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstddef>
#include <numbers>
#include <stdexcept>
#include <string>

#include "trackride/errors.hpp"

namespace trackride {

std::uint64_t TerrainRandom::next() {
  // SplitMix64 (Steele, Lea and Flood 2014).
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

double TerrainRandom::uniform() { return (static_cast<double>(next() >> 11) + 0.5) * 0x1.0p-53; }

double TerrainRandom::normal() {
  if (has_spare_) {
    has_spare_ = false;
    return spare_;
  }
  const double r = std::sqrt(-2.0 * std::log(uniform())), phi = 2.0 * std::numbers::pi * uniform();
  spare_ = r * std::sin(phi);
  has_spare_ = true;
  return r * std::cos(phi);
}

double iso8608_class_gd_m3(char road_class) {
  if (road_class < 'A' || road_class > 'H') throw std::invalid_argument("ISO 8608 classes are A to H");
  return 16e-6 * std::pow(4.0, road_class - 'A');
}

namespace {

constexpr double kN0 = 0.1;  // cycles/m

void check(const Iso8608Spec& s) {
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (!positive(s.gd_n0_m3)) throw std::invalid_argument("G_d(n0) must be positive");
  if (!(s.waviness >= 0.0 && s.waviness <= 5.0)) throw std::invalid_argument("waviness must be in [0, 5]");
  if (!positive(s.spacing_m) || !positive(s.n_low_per_m) || !(s.n_high_per_m > s.n_low_per_m) ||
      !(s.n_high_per_m <= 0.5 / s.spacing_m))
    throw std::invalid_argument("the band must lie in (0, 1 / (2 spacing)]");
  if (!positive(s.length_m) || !(s.length_m / s.spacing_m <= 1e7))
    throw std::invalid_argument("length_m must be positive and at most 1e7 points");
  if (!(s.fade_m >= 0.0 && 2.0 * s.fade_m <= s.length_m)) throw std::invalid_argument("fade_m must fit twice in length_m");
  if (!std::isfinite(s.start_m)) throw std::invalid_argument("start_m must be finite");
}

void check_stop(const std::atomic<int>* stop) {
  if (stop && stop->load() != 0) throw Interrupted(stop->load());
}

// kissfft factors N and runs a generic butterfly of p operations per point
// for each prime factor p above 5: a 50 km road of 1000002 = 2 3 166667
// points ran for more than 12 minutes. Beyond 1e7 such operations (about
// 0.1 s) another route gives the same transform (its rounding differs, at
// 1e-16).
bool kissfft_is_quick(std::size_t n) {
  double generic = 0.0;  // the sum of n's prime factors above 5, with multiplicity
  std::size_t rest = n;
  for (std::size_t p = 2; p * p <= rest; ++p)
    while (rest % p == 0) {
      if (p > 5) generic += static_cast<double>(p);
      rest /= p;
    }
  if (rest > 5) generic += static_cast<double>(rest);
  return static_cast<double>(n) * generic <= 1e7;
}

// The forward DFT X_k = sum_j x_j e^{-2 pi i j k / m} of a power-of-2 length
// m, in pieces that look at the stop flag: one kissfft call on 2^21 points
// runs for 0.35 s here (1.5 s under the sanitizers), longer than a stop may
// take. Beyond 2^16 points, by the four-step split m = m1 m2 with j = j1 +
// m1 j2 and k = k2 + m2 k1: m1 transforms of length m2 over j2, the twiddle
// e^{-2 pi i j1 k2 / m}, then m2 transforms of length m1 over j1.
std::vector<std::complex<double>> stoppable_forward_fft(const std::vector<std::complex<double>>& x,
                                                        const std::atomic<int>* stop) {
  const std::size_t m = x.size();
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> out;
  if (m <= (std::size_t{1} << 16)) {
    fft.fwd(out, x);
    return out;
  }
  std::size_t m1 = 1;
  while (m1 * m1 < m) m1 *= 2;
  const std::size_t m2 = m / m1;
  std::vector<std::complex<double>> column(m2), row(m1), transformed, inner(m);
  for (std::size_t j1 = 0; j1 < m1; ++j1) {
    if (j1 % 64 == 0) check_stop(stop);
    for (std::size_t j2 = 0; j2 < m2; ++j2) column[j2] = x[j1 + m1 * j2];
    fft.fwd(transformed, column);
    for (std::size_t k2 = 0; k2 < m2; ++k2) {
      const auto turns = static_cast<double>((j1 * k2) % m);  // exact in integers
      inner[j1 * m2 + k2] = transformed[k2] * std::polar(1.0, -2.0 * std::numbers::pi * turns / static_cast<double>(m));
    }
  }
  out.resize(m);
  for (std::size_t k2 = 0; k2 < m2; ++k2) {
    if (k2 % 64 == 0) check_stop(stop);
    for (std::size_t j1 = 0; j1 < m1; ++j1) row[j1] = inner[j1 * m2 + k2];
    fft.fwd(transformed, row);
    for (std::size_t k1 = 0; k1 < m1; ++k1) out[k2 + m2 * k1] = transformed[k1];
  }
  return out;
}

// z_j = (1/M) sum_k Z_k e^{2 pi i j k / M} by Bluestein: with jk = (j^2 + k^2 -
// (k - j)^2) / 2 and w_m = e^{i pi m^2 / M}, z_j = (w_j / M) sum_k (Z_k w_k)
// conj(w_{j-k}), a convolution done with power-of-2 FFTs.
std::vector<std::complex<double>> bluestein_inverse(const std::vector<std::complex<double>>& spectrum,
                                                    const std::atomic<int>* stop) {
  const std::size_t n = spectrum.size();
  std::size_t m = 1;
  while (m < 2 * n - 1) m *= 2;
  // w_k = e^{i pi k^2 / M}, the angle from k^2 mod 2M in integers (exact: k <
  // 1e7, k^2 < 2^64).
  auto w = [n](std::size_t k) {
    const auto r = static_cast<double>((static_cast<std::uint64_t>(k) * k) % (2 * n));
    return std::polar(1.0, std::numbers::pi * r / static_cast<double>(n));
  };
  std::vector<std::complex<double>> a(m, 0.0), b(m, 0.0);
  for (std::size_t k = 0; k < n; ++k) {
    if (k % 65536 == 0) check_stop(stop);
    const std::complex<double> wk = w(k);
    a[k] = spectrum[k] * wk;
    b[k] = std::conj(wk);
    if (k > 0) b[m - k] = b[k];  // conj(w_{-k}) = conj(w_k)
  }
  std::vector<std::complex<double>> fa = stoppable_forward_fft(a, stop);
  const std::vector<std::complex<double>> fb = stoppable_forward_fft(b, stop);
  // The circular convolution's inverse transform as conj(fwd(conj(.))) / m.
  for (std::size_t k = 0; k < m; ++k) fa[k] = std::conj(fa[k] * fb[k]);
  a = stoppable_forward_fft(fa, stop);
  std::vector<std::complex<double>> z(n);
  for (std::size_t j = 0; j < n; ++j) {
    if (j % 65536 == 0) check_stop(stop);
    z[j] = w(j) * std::conj(a[j]) / (static_cast<double>(m) * static_cast<double>(n));
  }
  return z;
}

// The real y_j = (1/N) sum_k Y_k e^{2 pi i j k / N} of a Hermitian spectrum
// (N even), as Eigen's inverse FFT gives it. Where kissfft would be slow,
// from the complex transform of half the length: z_j = y_2j + i y_2j+1 has
// Z_k = ((Y_k + Y_k+M) + i e^{2 pi i k / N} (Y_k - Y_k+M)) / 2, M = N / 2.
std::vector<double> inverse_dft(const std::vector<std::complex<double>>& spectrum, const std::atomic<int>* stop) {
  const std::size_t n = spectrum.size();
  Eigen::FFT<double> fft;
  std::vector<double> y;
  if (kissfft_is_quick(n)) {
    fft.inv(y, spectrum);
    return y;
  }
  const std::size_t half = n / 2;
  std::vector<std::complex<double>> folded(half);
  for (std::size_t k = 0; k < half; ++k) {
    const std::complex<double> twiddle = std::polar(1.0, 2.0 * std::numbers::pi * static_cast<double>(k) / static_cast<double>(n));
    folded[k] = 0.5 * ((spectrum[k] + spectrum[k + half]) +
                       std::complex<double>(0.0, 1.0) * twiddle * (spectrum[k] - spectrum[k + half]));
  }
  std::vector<std::complex<double>> z;
  if (kissfft_is_quick(half))
    fft.inv(z, folded);
  else
    z = bluestein_inverse(folded, stop);
  y.resize(n);
  for (std::size_t j = 0; j < half; ++j) {
    y[2 * j] = z[j].real();
    y[2 * j + 1] = z[j].imag();
  }
  return y;
}

}  // namespace

double iso8608_band_variance_m2(const Iso8608Spec& s, double from_per_m, double to_per_m) {
  const double lo = std::max(from_per_m, s.n_low_per_m), hi = std::min(to_per_m, s.n_high_per_m);
  if (!(hi > lo)) return 0.0;
  const double w = s.waviness, a = lo / kN0, b = hi / kN0;
  // integral of G0 (n / n0)^-w dn = G0 n0 (b^(1-w) - a^(1-w)) / (1 - w), or G0 n0 ln(b / a) at w = 1.
  const double integral = std::abs(w - 1.0) < 1e-12 ? std::log(b / a) : (std::pow(b, 1.0 - w) - std::pow(a, 1.0 - w)) / (1.0 - w);
  return s.gd_n0_m3 * kN0 * integral;
}

double iso8608_rms_m(const Iso8608Spec& s) {
  check(s);
  return std::sqrt(iso8608_band_variance_m2(s, s.n_low_per_m, s.n_high_per_m));
}

namespace {

// The profile of iso8608_profile with the variance of each bin from
// `band_variance(from, to)` (m^2, for the frequencies from..to cycles/m).
template <class BandVariance>
void spectral_profile(const Iso8608Spec& s, const BandVariance& band_variance, std::vector<double>& x_m,
                      std::vector<double>& y_m) {
  check(s);
  const auto points = static_cast<std::size_t>(std::llround(s.length_m / s.spacing_m)) + 1;
  // An even FFT length of at least the stretch; frequencies k / (N dx).
  const std::size_t n = points + (points % 2);
  const double dn = 1.0 / (static_cast<double>(n) * s.spacing_m);
  std::vector<std::complex<double>> spectrum(n, 0.0);
  TerrainRandom random(s.seed);
  for (std::size_t k = 1; k < n / 2; ++k) {
    if (k % 65536 == 0) check_stop(s.stop);
    // Each bin carries the variance of the band's part within it, so that
    // the total is the band's integral however coarse the bins (a steep
    // spectrum is not a Riemann sum at its low end).
    const double f = static_cast<double>(k) * dn;
    const double variance = band_variance(f - 0.5 * dn, f + 0.5 * dn);
    if (!(variance > 0.0)) continue;
    double a, b;
    if (s.random_amplitudes) {
      const double sigma = std::sqrt(variance);
      a = sigma * random.normal();
      b = sigma * random.normal();
    } else {  // the same mean energy a^2 + b^2 = 2 variance, in every bin
      const double amplitude = std::sqrt(2.0 * variance), phase = 2.0 * std::numbers::pi * random.uniform();
      a = amplitude * std::cos(phase);
      b = amplitude * std::sin(phase);
    }
    // y_j = sum_k a_k cos(2 pi k j / N) + b_k sin(...): Y_k = (N / 2)(a_k - i b_k), Hermitian.
    spectrum[k] = 0.5 * static_cast<double>(n) * std::complex<double>(a, -b);
    spectrum[n - k] = std::conj(spectrum[k]);
  }
  const std::vector<double> y = inverse_dft(spectrum, s.stop);
  x_m.resize(points);
  y_m.resize(points);
  for (std::size_t j = 0; j < points; ++j) {
    const double x = static_cast<double>(j) * s.spacing_m;
    const double d = std::min(x, s.length_m - x);
    x_m[j] = s.start_m + x;
    y_m[j] = y[j] * course_fade(d, s.fade_m) + 0.0;  // no -0 in files
  }
}

// The KRC lane designs' octave-band RMS, in, waves of 0.3-0.6 m first
// (docs/RIDE.md §3, measured from the designs after removing the linear
// trend), and the lanes' ratings.
constexpr std::array<double, 5> kKrcLane_in = {1.0, 1.5, 2.0, 3.0, 4.0};
constexpr double kKrcOctaveRms_in[5][7] = {
    {0.14, 0.17, 0.31, 0.54, 0.82, 0.59, 0.43}, {0.07, 0.10, 0.34, 0.75, 1.32, 0.83, 0.76},
    {0.09, 0.14, 0.48, 1.19, 1.44, 0.74, 0.34}, {0.07, 0.14, 0.41, 1.15, 2.40, 1.16, 0.62},
    {0.13, 0.19, 0.58, 1.80, 3.20, 1.90, 1.80}};

std::array<double, 7> lane_shares(std::size_t lane) {
  std::array<double, 7> share{};
  double total = 0.0;
  for (std::size_t k = 0; k < 7; ++k) total += share[k] = kKrcOctaveRms_in[lane][k] * kKrcOctaveRms_in[lane][k];
  for (double& v : share) v /= total;
  return share;
}

}  // namespace

std::array<double, 7> krc_octave_shares(double rating_in) {
  if (!(rating_in > 0.0) || !std::isfinite(rating_in)) throw std::invalid_argument("krc shape: the rating must be positive");
  if (rating_in <= kKrcLane_in.front()) return lane_shares(0);
  if (rating_in >= kKrcLane_in.back()) return lane_shares(kKrcLane_in.size() - 1);
  std::size_t hi = 1;
  while (kKrcLane_in[hi] < rating_in) ++hi;
  const double t = (rating_in - kKrcLane_in[hi - 1]) / (kKrcLane_in[hi] - kKrcLane_in[hi - 1]);
  const std::array<double, 7> a = lane_shares(hi - 1), b = lane_shares(hi);
  std::array<double, 7> share{};
  for (std::size_t k = 0; k < 7; ++k) share[k] = (1.0 - t) * a[k] + t * b[k];
  return share;
}

void iso8608_profile(const Iso8608Spec& s, std::vector<double>& x_m, std::vector<double>& y_m) {
  spectral_profile(s, [&](double from, double to) { return iso8608_band_variance_m2(s, from, to); }, x_m, y_m);
}

void rms_course_profile(const RmsCourseSpec& c, std::vector<double>& x_m, std::vector<double>& y_m) {
  Iso8608Spec spec;
  spec.seed = c.seed;
  spec.length_m = c.length_m;
  spec.start_m = c.start_m;
  spec.n_low_per_m = 1.0 / c.longest_wave_m;
  spec.n_high_per_m = 1.0 / c.shortest_wave_m;
  spec.random_amplitudes = false;  // every course holds the spectrum itself (simplePSD.m)
  spec.stop = c.stop;
  if (!(c.rms_m > 0.0) || !std::isfinite(c.rms_m)) throw std::invalid_argument("rms course: the RMS must be positive");
  if (!(c.shortest_wave_m >= 2.0 * spec.spacing_m && c.longest_wave_m > c.shortest_wave_m))
    throw std::invalid_argument("rms course: the band must run from at least 0.1 m to a longer wave");
  if (!(c.length_m >= 2.0 * spec.fade_m + c.longest_wave_m))
    throw std::invalid_argument("rms course: shorter than its fades and one longest wave");
  if (c.spectrum == RmsCourseSpectrum::kMinus2) {
    iso8608_profile(spec, x_m, y_m);  // the shape; its G_d(n0) is scaled away below
  } else {
    if (!(c.shortest_wave_m >= kKrcShortestWave_m * (1.0 - 1e-12) && c.longest_wave_m <= kKrcLongestWave_m * (1.0 + 1e-12)))
      throw std::invalid_argument("rms course: the KRC shape is defined for waves of 0.3 to 38.4 m");
    // Octave k holds waves of 0.3 2^k to 0.3 2^(k+1) m, frequencies
    // lo_k..2 lo_k with lo_k = 1 / (0.6 2^k); on it G = g_k n^-2, whose
    // integral over the octave, g_k / (2 lo_k), is its share.
    const std::array<double, 7> share = krc_octave_shares(c.rms_m / 0.0254);
    spectral_profile(spec, [&](double from, double to) {
      double variance = 0.0;
      for (std::size_t k = 0; k < 7; ++k) {
        const double lo_k = 1.0 / (2.0 * kKrcShortestWave_m * std::ldexp(1.0, static_cast<int>(k)));
        const double a = std::max({from, lo_k, spec.n_low_per_m}), b = std::min({to, 2.0 * lo_k, spec.n_high_per_m});
        if (b > a) variance += share[k] * 2.0 * lo_k * (1.0 / a - 1.0 / b);
      }
      return variance;
    }, x_m, y_m);
  }
  double sum_sq = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < x_m.size(); ++k)
    if (x_m[k] >= c.start_m + spec.fade_m && x_m[k] <= c.start_m + c.length_m - spec.fade_m) {
      sum_sq += y_m[k] * y_m[k];
      ++count;
    }
  if (!(sum_sq > 0.0))
    throw std::invalid_argument("rms course: its band of waves holds none of the course's frequencies, which are "
                                "1 / length_m apart: widen the band or lengthen the course");
  const double scale = c.rms_m / std::sqrt(sum_sq / static_cast<double>(count));
  for (double& y : y_m) y = y * scale + 0.0;  // no -0 in files
}

}  // namespace trackride
