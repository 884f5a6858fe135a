// ISO 8608 roads: the PSD averaged over seeds is the standard's, the RMS the
// integral of it, each seed one road; RMS courses have their rating as their
// RMS; half-round obstacles give the exact dilation of a half cylinder.
#include "trackride/terrain.hpp"

#include <gtest/gtest.h>

#include <unsupported/Eigen/FFT>

#include <array>
#include <cmath>
#include <complex>
#include <numbers>

#include "trackride/road.hpp"
#include "trackride/trajectory.hpp"

namespace trackride {
namespace {

TEST(Terrain, ClassesAreTheGeometricMeansOfTheStandardsRanges) {
  EXPECT_DOUBLE_EQ(iso8608_class_gd_m3('A'), 16e-6);
  EXPECT_DOUBLE_EQ(iso8608_class_gd_m3('C'), 256e-6);
  EXPECT_DOUBLE_EQ(iso8608_class_gd_m3('H'), 16e-6 * std::pow(4.0, 7));
  EXPECT_THROW(iso8608_class_gd_m3('I'), std::invalid_argument);
}

TEST(Terrain, MeanPsdOverSeedsIsTheStandardsAndTheRmsItsIntegral) {
  Iso8608Spec spec;
  spec.length_m = 204.8;  // 4096 points of 5 cm, one FFT bin per 1 / 204.8 cycles/m
  spec.fade_m = 0.0;
  const int seeds = 200;
  const std::size_t n = 4096;
  const double dn = 1.0 / (static_cast<double>(n) * spec.spacing_m);
  std::vector<double> mean_psd(n / 2, 0.0);
  Eigen::FFT<double> fft;
  double mean_square = 0.0;
  for (int seed = 1; seed <= seeds; ++seed) {
    spec.seed = static_cast<std::uint64_t>(seed);
    std::vector<double> x, y;
    iso8608_profile(spec, x, y);
    ASSERT_EQ(y.size(), n + 1);
    // Periodogram of the first n points (the generated period): G(n_k) = 2 |Y_k|^2 dx / N.
    std::vector<std::complex<double>> spectrum;
    const std::vector<double> period(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    fft.fwd(spectrum, period);
    for (std::size_t k = 1; k < n / 2; ++k)
      mean_psd[k] += 2.0 * std::norm(spectrum[k]) * spec.spacing_m / static_cast<double>(n) / seeds;
    for (std::size_t j = 0; j < n; ++j) mean_square += y[j] * y[j] / static_cast<double>(n) / seeds;
  }
  // Octave bands of the mean periodogram against G_d(n0) (n / n0)^-2.
  for (double lo = 0.0125; lo < 2.0; lo *= 2.0) {
    double measured = 0.0, target = 0.0;
    for (std::size_t k = 1; k < n / 2; ++k) {
      const double f = static_cast<double>(k) * dn;
      if (f < lo || f >= 2.0 * lo || f < spec.n_low_per_m || f > spec.n_high_per_m) continue;
      measured += mean_psd[k];
      target += iso8608_band_variance_m2(spec, f - 0.5 * dn, f + 0.5 * dn) / dn;  // G_d averaged over the bin
    }
    if (target > 0.0) {
      EXPECT_NEAR(measured / target, 1.0, 0.12) << "band from " << lo << " cycles/m";
    }
  }
  // The RMS: the integral of the PSD over the band (G0 n0^2 (1/n_lo - 1/n_hi) at w = 2).
  const double rms = iso8608_rms_m(spec);
  EXPECT_NEAR(rms, std::sqrt(256e-6 * 0.01 * (1.0 / 0.011 - 1.0 / 2.83)), 1e-12);
  EXPECT_NEAR(std::sqrt(mean_square), rms, 0.03 * rms);
}

TEST(Terrain, EachSeedIsOneRoad) {
  Iso8608Spec spec;
  spec.length_m = 100.0;
  spec.start_m = 20.0;
  std::vector<double> x1, y1, x2, y2, x3, y3;
  iso8608_profile(spec, x1, y1);
  iso8608_profile(spec, x2, y2);
  spec.seed = 2;
  iso8608_profile(spec, x3, y3);
  EXPECT_EQ(y1, y2);  // bit for bit
  EXPECT_NE(y1, y3);
  EXPECT_EQ(x1.front(), 20.0);
  EXPECT_EQ(y1.front(), 0.0);  // faded in from the flat before start_m
  EXPECT_EQ(y1.back(), 0.0);
  // The generator's first draws, pinned (regression values of SplitMix64 from seed 1).
  TerrainRandom r(1);
  EXPECT_EQ(r.next(), 0x910A2DEC89025CC1ull);
}

// An RMS course is rated by the RMS of its heights over its full-amplitude
// stretch, exactly, and is the -2-slope spectrum over waves of 0.3 to 10 m:
// ISO 8608's generator on that band, scaled.
TEST(Terrain, AnRmsCourseHasItsRatingAsItsRmsAndTheSourcedBand) {
  const double rms_m = 2.0 * 0.0254, start_m = 20.0, length_m = 300.0;
  RmsCourseSpec course{rms_m, 7, length_m, start_m};
  std::vector<double> x, y;
  rms_course_profile(course, x, y);
  double sum_sq = 0.0;
  std::size_t count = 0;
  for (std::size_t k = 0; k < x.size(); ++k)
    if (x[k] >= start_m + 5.0 && x[k] <= start_m + length_m - 5.0) {
      sum_sq += y[k] * y[k];
      ++count;
    }
  EXPECT_NEAR(std::sqrt(sum_sq / static_cast<double>(count)), rms_m, 1e-12 * rms_m);
  EXPECT_EQ(y.front(), 0.0);
  EXPECT_EQ(y.back(), 0.0);
  Iso8608Spec band;
  band.seed = 7;
  band.length_m = length_m;
  band.start_m = start_m;
  band.n_low_per_m = 0.1;
  band.n_high_per_m = 1.0 / 0.3;
  band.random_amplitudes = false;
  std::vector<double> xb, yb;
  iso8608_profile(band, xb, yb);
  ASSERT_EQ(xb, x);
  const double ratio = y[x.size() / 2] / yb[x.size() / 2];
  for (std::size_t k = 0; k < x.size(); ++k) EXPECT_NEAR(y[k], ratio * yb[k], 1e-12 * rms_m) << k;
  std::vector<double> x2, y2;
  rms_course_profile(course, x2, y2);
  EXPECT_EQ(y2, y);  // one course per seed
  course.seed = 8;
  rms_course_profile(course, x2, y2);
  EXPECT_NE(y2, y);
  course.length_m = 19.0;
  EXPECT_THROW(rms_course_profile(course, x2, y2), std::invalid_argument);
}

// The KRC shape: each lane's octave-band variances, as shares, at its rating;
// between lanes the shares interpolated linearly; outside them the nearest
// lane's. A course of that shape holds them octave by octave (its
// periodogram summed over each octave, to the leakage of its 5 m fades).
TEST(Terrain, AKrcShapedCourseHoldsTheLanesOctaveBandShares) {
  const std::array<double, 7> lane3 = krc_octave_shares(3.0);
  const double rms3_in[7] = {0.07, 0.14, 0.41, 1.15, 2.40, 1.16, 0.62};
  double total = 0.0;
  for (double r : rms3_in) total += r * r;
  for (std::size_t k = 0; k < 7; ++k) EXPECT_NEAR(lane3[k], rms3_in[k] * rms3_in[k] / total, 1e-15) << k;
  const std::array<double, 7> lane2 = krc_octave_shares(2.0), mid = krc_octave_shares(2.5);
  double sum = 0.0;
  for (std::size_t k = 0; k < 7; ++k) {
    EXPECT_NEAR(mid[k], 0.5 * (lane2[k] + lane3[k]), 1e-15) << k;
    sum += mid[k];
  }
  EXPECT_NEAR(sum, 1.0, 1e-14);
  EXPECT_EQ(krc_octave_shares(0.5), krc_octave_shares(1.0));
  EXPECT_EQ(krc_octave_shares(5.0), krc_octave_shares(4.0));
  EXPECT_THROW(krc_octave_shares(0.0), std::invalid_argument);

  RmsCourseSpec course{3.0 * 0.0254, 3, 1000.0, 0.0};
  course.longest_wave_m = 9.6;  // five whole octaves
  course.spectrum = RmsCourseSpectrum::kKrc;
  std::vector<double> x, y;
  rms_course_profile(course, x, y);
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, y);
  const double n = static_cast<double>(y.size()), length = n * 0.05;
  double octave[5] = {}, in_band = 0.0, share_sum = 0.0;
  for (std::size_t k = 1; k < y.size() / 2; ++k) {
    const double wave = length / static_cast<double>(k), power = 2.0 * std::norm(spectrum[k]) / (n * n);
    for (int o = 0; o < 5; ++o)
      if (wave >= 0.3 * std::ldexp(1.0, o) && wave < 0.3 * std::ldexp(1.0, o + 1)) octave[o] += power;
  }
  for (int o = 0; o < 5; ++o) {
    in_band += octave[o];
    share_sum += lane3[o];
  }
  for (int o = 0; o < 5; ++o) EXPECT_NEAR(octave[o] / in_band, lane3[o] / share_sum, 0.03 * lane3[o] / share_sum) << o;
  // The -2 shape has 10 times the KRC shape's share in the shortest octave.
  EXPECT_LT(lane3[0] / share_sum, 0.01);
  course.longest_wave_m = 40.0;
  EXPECT_THROW(rms_course_profile(course, x, y), std::invalid_argument);
}

// Without random amplitudes every bin of the grid holds exactly its share of
// the PSD: the periodogram of the unfaded profile is G_d bin by bin.
// Fixed amplitudes put the PSD itself in every bin: for an even grid of 2000
// points, and for lengths whose FFT length has large prime factors, which
// take another route to the same inverse DFT, the complex one of half the
// length, by kissfft (6404 = 4 x 1601 points) or by Bluestein's convolution
// (6334 = 2 x 3167; 80018 = 2 x 40009, whose convolution of 2^17 points is
// done in the four-step pieces that look at the stop flag).
TEST(Terrain, FixedAmplitudesPutThePsdItselfInEveryBin) {
  for (std::size_t points : {2000u, 6404u, 6334u, 80018u}) {
    Iso8608Spec spec;
    spec.random_amplitudes = false;
    spec.fade_m = 0.0;
    spec.length_m = static_cast<double>(points - 1) * spec.spacing_m;  // an even grid, no padding
    std::vector<double> x, y;
    iso8608_profile(spec, x, y);
    ASSERT_EQ(y.size(), points);
    // The periodogram by kissfft at every bin of the short grids, by the
    // DFT's definition at every 97th of the long one (kissfft would take 20 s).
    const bool long_grid = points > 10000;
    const std::size_t stride = long_grid ? 97 : 1;
    std::vector<std::complex<double>> spectrum;
    Eigen::FFT<double> fft;
    if (!long_grid) fft.fwd(spectrum, y);
    auto bin = [&](std::size_t k) {
      if (!long_grid) return spectrum[k];
      std::complex<double> sum = 0.0;
      for (std::size_t j = 0; j < points; ++j)
        sum += y[j] * std::polar(1.0, -2.0 * std::numbers::pi * static_cast<double>((j * k) % points) / static_cast<double>(points));
      return sum;
    };
    const double n = static_cast<double>(y.size()), dn = 1.0 / (n * spec.spacing_m);
    for (std::size_t k = 1; k < y.size() / 2; k += stride) {
      const double f = static_cast<double>(k) * dn;
      // Bin energy (a^2 + b^2) / 2 is the band's variance within the bin.
      const double energy = 2.0 * std::norm(bin(k)) / (n * n);
      ASSERT_NEAR(energy, iso8608_band_variance_m2(spec, f - 0.5 * dn, f + 0.5 * dn), 1e-12 * spec.gd_n0_m3)
          << points << " points, bin " << k;
    }
  }
}

// A 50 km road: 1000002 = 2 x 3 x 166667 points, which kissfft took more than
// 12 CPU minutes over (it did not finish). Its heights hold the band's
// variance, and a stop flag ends the generation.
TEST(Terrain, AFiftyKilometreRoadIsGenerated) {
  Iso8608Spec spec;
  spec.length_m = 50000.0;
  spec.fade_m = 0.0;
  std::vector<double> x, y;
  iso8608_profile(spec, x, y);
  ASSERT_EQ(y.size(), 1000001u);
  double sum2 = 0.0;
  for (double v : y) sum2 += v * v;
  EXPECT_NEAR(std::sqrt(sum2 / static_cast<double>(y.size())), iso8608_rms_m(spec), 0.03 * iso8608_rms_m(spec));
  const std::atomic<int> stop{2};
  spec.stop = &stop;
  EXPECT_THROW(iso8608_profile(spec, x, y), Interrupted);
}

TEST(Terrain, HalfRoundTrajectoryIsTheExactDilationOfAHalfCylinder) {
  // A wheel of radius R over a half cylinder of radius h: the centre rides at
  // R on the flat, on the circle of radius R about each foot, and on the
  // circle of radius R + h about the axis: the highest of the three.
  const double h = 0.2, x0 = 2.0, R = 0.3;
  const HalfRoundRoad road(h, x0);
  const Trajectory t = Trajectory::build(road, R, 0.0, 4.0, 0.001);
  auto exact = [&](double x) {
    double y = R;
    for (double foot : {x0 - h, x0 + h})
      if (std::abs(x - foot) <= R) y = std::max(y, std::sqrt(R * R - (x - foot) * (x - foot)));
    if (std::abs(x - x0) <= R + h) y = std::max(y, std::sqrt((R + h) * (R + h) - (x - x0) * (x - x0)));
    return y;
  };
  double worst = 0.0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    const double x = static_cast<double>(k) * 0.001;
    worst = std::max(worst, std::abs(t.node_y_m(k) - exact(x)));
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_NEAR(t.at(x0).y_m, R + h, 1e-12);
  std::size_t hint = 0;
  EXPECT_EQ(road.at(x0 - h - 1e-3, hint).y_m, 0.0);
  EXPECT_NEAR(road.at(x0 + 0.1, hint).y_m, std::sqrt(h * h - 0.01), 1e-15);
}

}  // namespace
}  // namespace trackride
