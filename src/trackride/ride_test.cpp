// Ride metrics against answers known in closed form: the standard's tabulated
// weightings, sines and sums of sines through the discrete filters, the
// absorbed power's check values, and a point's acceleration by differencing
// a prescribed motion.
#include "trackride/ride.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>

namespace trackride {
namespace {

constexpr double kPi = std::numbers::pi;

// Feeds a(t) sampled at `rate_hz` for `duration_s`; metrics after `window_s`.
RideMetrics meter(const std::function<double(double)>& az, const std::function<double(double)>& ax,
                  double rate_hz, double duration_s, double window_s) {
  RideMeter m(rate_hz, window_s);
  const long n = std::lround(duration_s * rate_hz);
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) / rate_hz;
    m.add(t, az(t), ax(t));
  }
  return m.finish();
}

double db(double ratio) { return 20.0 * std::log10(ratio); }

TEST(Ride, WeightingsMatchTheStandardsTable) {
  // ISO 2631-1 Table 3 (Wk) and Table 4 (Wd), as their factors.
  const std::pair<double, double> wk[] = {{0.5, 0.418}, {1.0, 0.482}, {5.0, 1.039}, {10.0, 0.988}, {80.0, 0.132}};
  for (const auto& [f, w] : wk) EXPECT_NEAR(std::abs(weighting_response(Weighting::kWk, f)), w, 0.0015) << f;
  const std::pair<double, double> wd[] = {{1.0, 1.011}, {5.0, 0.409}};
  for (const auto& [f, w] : wd) EXPECT_NEAR(std::abs(weighting_response(Weighting::kWd, f)), w, 0.0015) << f;
}

TEST(Ride, WeightedSinesMatchTheAnalogWeightingWithinATenthOfADecibel) {
  // The whole discrete chain (interpolation below 2 kHz, prewarped bilinear
  // sections) at the rates it accepts, 0.5 to 80 Hz.
  for (double rate : {kMinRideSampleRate_hz, 1000.0, 2000.0, 4096.0}) {
    for (double f : {0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 31.5, 50.0, 63.0, 80.0}) {
      const double a_rms = 1.0, amp = a_rms * std::numbers::sqrt2;
      const double window = 8.0, duration = window + std::max(4.0, 20.0 / f);
      const RideMetrics m = meter([&](double t) { return amp * std::sin(2 * kPi * f * t); },
                                  [&](double t) { return amp * std::cos(2 * kPi * f * t); }, rate, duration, window);
      const double wk = std::abs(weighting_response(Weighting::kWk, f));
      const double wd = std::abs(weighting_response(Weighting::kWd, f));
      EXPECT_LT(std::abs(db(m.vertical.aw_rms_mps2 / (a_rms * wk))), 0.1) << rate << " Hz rate, " << f << " Hz";
      EXPECT_LT(std::abs(db(m.longitudinal.aw_rms_mps2 / (a_rms * wd))), 0.1) << rate << " Hz rate, " << f << " Hz";
      // The absorbed power is a square: 0.1 dB of its filter is 2.3 %.
      const double h = std::abs(absorbed_power_response(f));
      EXPECT_LT(std::abs(10.0 * std::log10(m.vertical.absorbed_power_W / std::pow(a_rms * h / 0.3048, 2))), 0.1)
          << rate << " Hz rate, " << f << " Hz";
    }
  }
}

TEST(Ride, AbsorbedPowerOfSinesIsPradkoAndLeesCheckValues) {
  // 1 m/s^2 RMS: 0.083 W at 1 Hz, 0.411 at 2, 2.109 at 5, 0.852 at 8, 0.136 at 20.
  const std::pair<double, double> checks[] = {{1, 0.083}, {2, 0.411}, {5, 2.109}, {8, 0.852}, {20, 0.136}};
  for (const auto& [f, watts] : checks) {
    const RideMetrics m = meter([&](double t) { return std::numbers::sqrt2 * std::sin(2 * kPi * f * t); },
                                [](double) { return 0.0; }, 1000.0, 30.0, 10.0);
    EXPECT_NEAR(m.vertical.absorbed_power_W, watts, 0.006 * watts + 0.0005) << f << " Hz";
  }
}

TEST(Ride, VdvMtvvAndCrestFactorOfASine) {
  // A steady sine of weighted amplitude A over T: VDV = A (3T/8)^(1/4), the
  // running RMS is the RMS, crest factor sqrt 2.
  const double f = 4.0, amp = 2.0, window = 10.0, duration = 30.0;
  const RideMetrics m = meter([&](double t) { return amp * std::sin(2 * kPi * f * t); }, [](double) { return 0.0; },
                              1000.0, duration, window);
  // The weighted amplitude: from the analog weighting (the filter's own error
  // within 0.05 dB), and from the measured RMS (the relations alone).
  const double aw = amp * std::abs(weighting_response(Weighting::kWk, f));
  const double measured = std::numbers::sqrt2 * m.vertical.aw_rms_mps2;
  EXPECT_NEAR(measured, aw, 6e-3 * aw);
  EXPECT_NEAR(m.duration_s, duration - window, 1e-3);
  const double vdv = measured * std::pow(3.0 * m.duration_s / 8.0, 0.25);
  EXPECT_NEAR(m.vertical.vdv_mps175, vdv, 2e-4 * vdv);
  EXPECT_NEAR(m.vertical.mtvv_mps2, m.vertical.aw_rms_mps2, 1e-3 * m.vertical.aw_rms_mps2);
  EXPECT_NEAR(m.vertical.crest_factor, std::numbers::sqrt2, 2e-3);
  EXPECT_EQ(m.longitudinal.aw_rms_mps2, 0.0);
}

TEST(Ride, RmsOfASumOfSinesAddsInPower) {
  const double f[] = {1.3, 4.7, 11.1, 37.0}, a[] = {0.5, 1.0, 0.7, 0.3};  // amplitudes, m/s^2
  auto signal = [&](double t) {
    double v = 0.0;
    for (int k = 0; k < 4; ++k) v += a[k] * std::sin(2 * kPi * f[k] * t + k);
    return v;
  };
  const RideMetrics m = meter(signal, signal, 1000.0, 70.0, 10.0);
  double wk2 = 0.0, wd2 = 0.0, p = 0.0;
  for (int k = 0; k < 4; ++k) {
    wk2 += std::pow(a[k] * std::abs(weighting_response(Weighting::kWk, f[k])), 2) / 2;
    wd2 += std::pow(a[k] * std::abs(weighting_response(Weighting::kWd, f[k])), 2) / 2;
    p += std::pow(a[k] * std::abs(absorbed_power_response(f[k])) / 0.3048, 2) / 2;
  }
  EXPECT_NEAR(m.vertical.aw_rms_mps2, std::sqrt(wk2), 5e-3 * std::sqrt(wk2));
  EXPECT_NEAR(m.longitudinal.aw_rms_mps2, std::sqrt(wd2), 5e-3 * std::sqrt(wd2));
  EXPECT_NEAR(m.vertical.absorbed_power_W, p, 1e-2 * p);
}

TEST(Ride, LegacyPeakIsTheUpwardPeakAfterThe30HzLowPass) {
  // A 5 Hz sine of 2 g passes the 4-pole 30 Hz Butterworth (|H| = 1 /
  // sqrt(1 + (5/30)^8)); at 30 Hz it is halved in power; a downward pulse
  // alone has no upward peak beyond its ringing.
  const double g = kStandardGravity_mps2;
  for (const auto& [f, gain] : {std::pair{5.0, 1.0 / std::sqrt(1.0 + std::pow(5.0 / 30.0, 8))},
                                std::pair{30.0, 1.0 / std::numbers::sqrt2}}) {
    const RideMetrics m = meter([&](double t) { return 2.0 * g * std::sin(2 * kPi * f * t); },
                                [](double) { return 0.0; }, 2000.0, 6.0, 2.0);
    EXPECT_NEAR(m.vertical.peak_accel_g, 2.0 * gain, 4e-3) << f;
  }
  const RideMetrics down = meter([&](double t) { return t > 1.0 && t < 1.05 ? -3.0 * g : 0.0; },
                                 [](double) { return 0.0; }, 1000.0, 3.0, 0.0);
  EXPECT_LT(down.vertical.peak_accel_g, 0.5);
  EXPECT_GE(down.vertical.peak_accel_g, 0.0);
}

TEST(Ride, APointsAccelerationIsTheSecondDerivativeOfItsPosition) {
  // A prescribed chassis motion; the point's ground position differenced
  // twice (central, h = 1e-4 s) against the closed form.
  auto xc = [](double t) { return 3.0 * t + 0.2 * std::sin(2.0 * t); };
  auto yc = [](double t) { return 0.1 * std::cos(5.0 * t); };
  auto psi = [](double t) { return 0.3 * std::sin(3.0 * t); };
  const double px = 2.006, py = 0.794;
  auto pos = [&](double t) {
    const double c = std::cos(psi(t)), s = std::sin(psi(t));
    return std::pair{xc(t) + c * px - s * py, yc(t) + s * px + c * py};
  };
  auto d2 = [](const std::function<double(double)>& f, double t, double h) {
    return (f(t + h) - 2 * f(t) + f(t - h)) / (h * h);
  };
  auto d1 = [](const std::function<double(double)>& f, double t, double h) { return (f(t + h) - f(t - h)) / (2 * h); };
  const double h = 1e-4;
  for (double t : {0.1, 0.7, 1.3, 2.9}) {
    const PointAcceleration a =
        point_acceleration(px, py, psi(t), d1(psi, t, h), d2(xc, t, h), d2(yc, t, h), d2(psi, t, h));
    EXPECT_NEAR(a.ax_mps2, d2([&](double u) { return pos(u).first; }, t, h), 1e-4) << t;
    EXPECT_NEAR(a.az_mps2, d2([&](double u) { return pos(u).second; }, t, h), 1e-4) << t;
  }
  // At rest with the chassis level: the point moves with the centre.
  const PointAcceleration still = point_acceleration(px, py, 0.0, 0.0, 0.5, -1.0, 0.0);
  EXPECT_DOUBLE_EQ(still.ax_mps2, 0.5);
  EXPECT_DOUBLE_EQ(still.az_mps2, -1.0);
}

TEST(Ride, ARateBelowTheFloorIsRefused) {
  EXPECT_THROW(RideMeter(399.0, 0.0), std::invalid_argument);
  EXPECT_THROW(RideMeter(std::nan(""), 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace trackride
