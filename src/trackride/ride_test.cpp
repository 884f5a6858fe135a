// Ride metrics against answers known in closed form: the standard's tabulated
// weightings, sines and sums of sines through the discrete filters, the
// absorbed power's check values, a point's acceleration by differencing a
// prescribed motion, an impulse against the analog filters' own response,
// and a pulse shorter than the meter's interval by its area.
#include "trackride/ride.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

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

// An analog section (c2 s^2 + c1 s + c0) / (d2 s^2 + d1 s + d0), from the
// standard's definitions (ISO 2631-1 Annex A; Pradko and Lee; Butterworth),
// written here again so that the check does not share the meter's code.
struct Section {
  double c2, c1, c0, d2, d1, d0;
};
std::vector<Section> iso_wk() {
  const double w1 = 2 * kPi * 0.4, w2 = 2 * kPi * 100, w3 = 2 * kPi * 12.5, w4 = w3, q4 = 0.63;
  const double w5 = 2 * kPi * 2.37, w6 = 2 * kPi * 3.35, q5 = 0.91, q6 = 0.91, g = (w5 / w6) * (w5 / w6);
  return {{1, 0, 0, 1, std::sqrt(2.0) * w1, w1 * w1},
          {0, 0, w2 * w2, 1, std::sqrt(2.0) * w2, w2 * w2},
          {0, 1 / w3, 1, 1 / (w4 * w4), 1 / (q4 * w4), 1},
          {g / (w5 * w5), g / (q5 * w5), g, 1 / (w6 * w6), 1 / (q6 * w6), 1}};
}
std::vector<Section> pradko_lee() { return {{0, 14.5, 0, 0, 1, 63}, {0, 1, 44, 1, 24, 750}}; }
std::vector<Section> butterworth_30hz() {
  const double w = 2 * kPi * 30;
  return {{0, 0, w * w, 1, 2 * std::sin(kPi / 8) * w, w * w}, {0, 0, w * w, 1, 2 * std::sin(3 * kPi / 8) * w, w * w}};
}

// The impulse response of a chain of sections, by integrating its state
// equations (controllable canonical form per section) with RK4 at 2 us from
// the state a unit Dirac leaves: each section's state takes B times the
// Dirac it receives and passes on D times it. Samples every `dt_s` to
// `duration_s`.
std::vector<double> impulse_response(const std::vector<Section>& chain, double dt_s, double duration_s) {
  struct Ss {  // x' = A x + B u, y = C x + D u, x of size n (1 or 2)
    int n;
    double a[2][2], b[2], c[2], d;
  };
  std::vector<Ss> ss;
  for (const Section& s : chain) {
    Ss q{};
    if (s.d2 == 0.0) {  // (c1 s + c0) / (d1 s + d0)
      const double a0 = s.d0 / s.d1, b1 = s.c1 / s.d1, b0 = s.c0 / s.d1;
      q.n = 1;
      q.a[0][0] = -a0;
      q.b[0] = 1;
      q.d = b1;
      q.c[0] = b0 - b1 * a0;
    } else {
      const double a1 = s.d1 / s.d2, a0 = s.d0 / s.d2, b2 = s.c2 / s.d2, b1 = s.c1 / s.d2, b0 = s.c0 / s.d2;
      q.n = 2;
      q.a[0][1] = 1;
      q.a[1][0] = -a0;
      q.a[1][1] = -a1;
      q.b[1] = 1;
      q.d = b2;
      q.c[0] = b0 - b2 * a0;
      q.c[1] = b1 - b2 * a1;
    }
    ss.push_back(q);
  }
  const std::size_t m = ss.size();
  std::vector<std::array<double, 2>> x(m, {0.0, 0.0});
  double dirac = 1.0;
  for (std::size_t k = 0; k < m; ++k) {
    for (int i = 0; i < ss[k].n; ++i) x[k][i] = ss[k].b[i] * dirac;
    dirac *= ss[k].d;
  }
  auto rate = [&](const std::vector<std::array<double, 2>>& s, std::vector<std::array<double, 2>>& ds) {
    double u = 0.0;  // the chain's input, zero after the Dirac
    for (std::size_t k = 0; k < m; ++k) {
      const Ss& q = ss[k];
      double y = q.d * u;
      for (int i = 0; i < q.n; ++i) {
        ds[k][i] = q.b[i] * u;
        for (int j = 0; j < q.n; ++j) ds[k][i] += q.a[i][j] * s[k][j];
        y += q.c[i] * s[k][i];
      }
      u = y;
    }
    return u;
  };
  const double h = 2e-6;
  const int per_sample = static_cast<int>(std::lround(dt_s / h));
  std::vector<double> out;
  std::vector<std::array<double, 2>> k1(m), k2(m), k3(m), k4(m), tmp(m);
  auto axpy = [&](const std::vector<std::array<double, 2>>& k, double f) {
    for (std::size_t i = 0; i < m; ++i) tmp[i] = {x[i][0] + f * k[i][0], x[i][1] + f * k[i][1]};
    return tmp;
  };
  const long samples = std::lround(duration_s / dt_s);
  for (long sample = 0; sample <= samples; ++sample) {
    out.push_back(rate(x, k1));
    for (int it = 0; it < per_sample; ++it) {
      rate(x, k1);
      rate(axpy(k1, 0.5 * h), k2);
      rate(axpy(k2, 0.5 * h), k3);
      rate(axpy(k3, h), k4);
      for (std::size_t i = 0; i < m; ++i)
        for (int j = 0; j < 2; ++j) x[i][j] += h / 6 * (k1[i][j] + 2 * k2[i][j] + 2 * k3[i][j] + k4[i][j]);
    }
  }
  return out;
}

// One impulse of area A (m/s) on a signal otherwise silent: each metric is
// the filter's impulse response h scaled by A (docs/RIDE.md s2, "A single
// impulse"): a_w = A (int h_w^2 / T)^1/2, VDV = A (int h_w^4)^1/4, MTVV =
// A (int over the 1 s after it of h_w^2)^1/2, crest factor max|h_w| / the RMS,
// absorbed power (A / 0.3048)^2 int h_P^2 / T, peak A max h_30 / g. Checked
// against the responses of the analog filters, integrated here on their own
// (impulse_response), for impulses anywhere between samples and at three
// sample rates: the meter takes the impulse in closed form, so neither
// moves a metric.
TEST(Ride, AnImpulsesMetricsAreTheFiltersOwnResponses) {
  const double area = 0.5, t_impulse = 10.0, settle = 5.0, end = 30.0;
  const double dt = 1e-5;  // the impulses' responses have decayed to 1e-8 in 12 s
  const std::vector<double> hw = impulse_response(iso_wk(), dt, 12.0);
  const std::vector<double> hp = impulse_response(pradko_lee(), dt, 12.0);
  const std::vector<double> hl = impulse_response(butterworth_30hz(), dt, 0.2);
  double e2 = 0, e4 = 0, e2_first_second = 0, hw_max = 0, ep = 0, hl_max = 0;
  for (std::size_t k = 0; k < hw.size(); ++k) {
    const double w = k == 0 || k + 1 == hw.size() ? 0.5 : 1.0;  // trapezoid
    e2 += w * hw[k] * hw[k] * dt;
    e4 += w * std::pow(hw[k], 4) * dt;
    if (k * dt <= 1.0) e2_first_second += w * hw[k] * hw[k] * dt;
    hw_max = std::max(hw_max, std::abs(hw[k]));
    ep += w * hp[k] * hp[k] * dt;
  }
  for (double v : hl) hl_max = std::max(hl_max, v);
  const double T = end - settle;
  for (const double rate : {1000.0, 400.0, 2048.0})
    for (const double offset : {0.0, 0.3, 0.71}) {
      SCOPED_TRACE("rate " + std::to_string(rate) + ", offset " + std::to_string(offset));
      std::vector<double> t, zero;
      for (long k = 0; k <= std::lround(end * rate); ++k) t.push_back(static_cast<double>(k) / rate);
      zero.assign(t.size(), 0.0);
      const RideMetrics m = ride_metrics(t, zero, {}, settle, {{t_impulse + offset / rate, area, 0.0}});
      EXPECT_NEAR(m.duration_s, T, 1.0 / rate);
      EXPECT_NEAR(m.vertical.aw_rms_mps2, area * std::sqrt(e2 / T), 1e-3 * m.vertical.aw_rms_mps2);
      EXPECT_NEAR(m.vertical.vdv_mps175, area * std::pow(e4, 0.25), 1e-3 * m.vertical.vdv_mps175);
      EXPECT_NEAR(m.vertical.mtvv_mps2, area * std::sqrt(e2_first_second), 1e-3 * m.vertical.mtvv_mps2);
      EXPECT_NEAR(m.vertical.crest_factor, hw_max / std::sqrt(e2 / T), 1e-3 * m.vertical.crest_factor);
      EXPECT_NEAR(m.vertical.absorbed_power_W, area * area / (0.3048 * 0.3048) * ep / T,
                  1e-3 * m.vertical.absorbed_power_W);
      EXPECT_NEAR(m.vertical.peak_accel_g, area * hl_max / kStandardGravity_mps2, 1e-3 * m.vertical.peak_accel_g);
    }
}

// A pulse shorter than the meter's millisecond (0.2 ms, as a stiff contact
// gives) reaches the meter through the velocity it changes: its area is
// kept wherever it falls, and its metrics are an impulse's of that area
// (within 1 %, the absorbed power within 2 %), where samples of the
// acceleration would catch its peak or miss it.
TEST(Ride, APulseShorterThanTheIntervalKeepsItsArea) {
  const double area = 0.5, width = 2e-4, settle = 5.0, end = 30.0;
  std::vector<double> t, zero;
  for (long k = 0; k <= std::lround(end * 1000); ++k) t.push_back(k / 1000.0);
  zero.assign(t.size(), 0.0);
  const RideMetrics impulse = ride_metrics(t, zero, {}, settle, {{10.0, area, 0.0}});
  for (const double start : {10.0, 10.0004, 10.00085}) {
    RideMeter m(1000.0, settle);
    // The velocity of a point given a half-sine pulse of acceleration.
    auto v = [&](double s) {
      if (s <= start) return 0.0;
      if (s >= start + width) return area;
      return area * 0.5 * (1.0 - std::cos(kPi * (s - start) / width));
    };
    for (double s : t) m.add_velocity(s, v(s), 0.0);
    const RideMetrics r = m.finish();
    // The signal at 1 kHz holds nothing above 500 Hz, where Pradko and Lee's
    // filter, falling as 1/f, still passes 0.7 % of an impulse's energy.
    EXPECT_NEAR(r.vertical.absorbed_power_W, impulse.vertical.absorbed_power_W, 2e-2 * impulse.vertical.absorbed_power_W)
        << start;
    EXPECT_NEAR(r.vertical.peak_accel_g, impulse.vertical.peak_accel_g, 1e-2 * impulse.vertical.peak_accel_g) << start;
    EXPECT_NEAR(r.vertical.aw_rms_mps2, impulse.vertical.aw_rms_mps2, 1e-2 * impulse.vertical.aw_rms_mps2) << start;
  }
}

}  // namespace
}  // namespace trackride
