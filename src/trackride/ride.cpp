#include "trackride/ride.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace trackride {

namespace {
// A chassis point's arm r from C in the ground frame: R(psi) (x, y), psi
// counter-clockwise (nose-up with x forward, y up).
struct GroundArm {
  double rx, ry;
};
GroundArm ground_arm(double x_m, double y_m, double pitch_rad) {
  const double c = std::cos(pitch_rad), s = std::sin(pitch_rad);
  return {c * x_m - s * y_m, s * x_m + c * y_m};
}
}  // namespace

PointAcceleration point_acceleration(double x_m, double y_m, double pitch_rad, double pitch_rate_radps,
                                     double chassis_ax_mps2, double chassis_ay_mps2, double pitch_acc_radps2) {
  const auto [rx, ry] = ground_arm(x_m, y_m, pitch_rad);
  const double w2 = pitch_rate_radps * pitch_rate_radps;
  // a_P = a_C + psi'' k x r - psi'^2 r, with k x (rx, ry) = (-ry, rx).
  return {chassis_ax_mps2 - pitch_acc_radps2 * ry - w2 * rx, chassis_ay_mps2 + pitch_acc_radps2 * rx - w2 * ry};
}

PointVelocity point_velocity(double x_m, double y_m, double pitch_rad, double chassis_vx_mps, double chassis_vy_mps,
                             double pitch_rate_radps) {
  // v_P = v_C + psi' k x r.
  const auto [rx, ry] = ground_arm(x_m, y_m, pitch_rad);
  return {chassis_vx_mps - pitch_rate_radps * ry, chassis_vy_mps + pitch_rate_radps * rx};
}

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// An analog section (c2 s^2 + c1 s + c0) / (d2 s^2 + d1 s + d0).
struct AnalogSection {
  double c2, c1, c0, d2, d1, d0;
  double prewarp_hz;  // where the bilinear transform matches it exactly (0: none)
  std::complex<double> at(double f_hz) const {
    const std::complex<double> s(0.0, kTwoPi * f_hz);
    return (c2 * s * s + c1 * s + c0) / (d2 * s * s + d1 * s + d0);
  }
};

// ISO 2631-1 Annex A: band limiting, a-v transition, upward step (Wk).
// Prewarping frequencies: at 2 kHz they bring the product within 0.03 dB of
// the analog weighting up to 80 Hz (0.07 dB without).
std::vector<AnalogSection> weighting_sections(Weighting weighting) {
  auto w = [](double f) { return kTwoPi * f; };
  const double w1 = w(0.4), w2 = w(100.0);
  std::vector<AnalogSection> out = {
      {1, 0, 0, 1, std::numbers::sqrt2 * w1, w1 * w1, 0.0},        // high-pass 0.4 Hz
      {0, 0, w2 * w2, 1, std::numbers::sqrt2 * w2, w2 * w2, 70.0},  // low-pass 100 Hz
  };
  const bool wk = weighting == Weighting::kWk;
  const double w3 = w(wk ? 12.5 : 2.0), w4 = w(wk ? 12.5 : 2.0), q4 = 0.63;
  out.push_back({0, 1 / w3, 1, 1 / (w4 * w4), 1 / (q4 * w4), 1, 60.0});  // a-v transition
  if (wk) {
    const double w5 = w(2.37), w6 = w(3.35), q5 = 0.91, q6 = 0.91, g = (w5 / w6) * (w5 / w6);
    out.push_back({g / (w5 * w5), g / (q5 * w5), g, 1 / (w6 * w6), 1 / (q6 * w6), 1, 40.0});  // upward step
  }
  return out;
}

// Pradko and Lee: 14.5 s (s + 44) / ((s + 63)(s^2 + 24 s + 750)), ft/s^2 in.
std::vector<AnalogSection> absorbed_power_sections() {
  return {{0, 14.5, 0, 0, 1, 63, 0.0}, {0, 1, 44, 1, 24, 750, 0.0}};
}

// 4-pole Butterworth low-pass at 30 Hz: poles at angles pi/8 and 3pi/8 from the imaginary axis.
std::vector<AnalogSection> legacy_lowpass_sections() {
  const double w = kTwoPi * 30.0;
  std::vector<AnalogSection> out;
  for (double k : {1.0, 3.0})
    out.push_back({0, 0, w * w, 1, 2.0 * std::sin(k * std::numbers::pi / 8.0) * w, w * w, 30.0});
  return out;
}

std::complex<double> response(const std::vector<AnalogSection>& sections, double f_hz) {
  std::complex<double> h = 1.0;
  for (const auto& s : sections) h *= s.at(f_hz);
  return h;
}

// A digital biquad, transposed direct form II.
struct Biquad {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
  double s1 = 0, s2 = 0;
  double step(double x) {
    const double y = b0 * x + s1;
    s1 = b1 * x - a1 * y + s2;
    s2 = b2 * x - a2 * y;
    return y;
  }
};

// Bilinear transform s = K (1 - z^-1) / (1 + z^-1), K = 2 pi f_p / tan(pi f_p T)
// (2 / T without prewarping).
Biquad bilinear(const AnalogSection& a, double rate_hz) {
  const double T = 1.0 / rate_hz;
  const double K = a.prewarp_hz > 0.0 ? kTwoPi * a.prewarp_hz / std::tan(std::numbers::pi * a.prewarp_hz * T) : 2.0 / T;
  const double K2 = K * K;
  auto map = [&](double c2, double c1, double c0) {
    return std::array<double, 3>{c2 * K2 + c1 * K + c0, 2.0 * (c0 - c2 * K2), c2 * K2 - c1 * K + c0};
  };
  const auto B = map(a.c2, a.c1, a.c0), A = map(a.d2, a.d1, a.d0);
  return {B[0] / A[0], B[1] / A[0], B[2] / A[0], A[1] / A[0], A[2] / A[0]};
}

struct Cascade {
  std::vector<Biquad> stages;
  Cascade(const std::vector<AnalogSection>& sections, double rate_hz) {
    for (const auto& s : sections) stages.push_back(bilinear(s, rate_hz));
  }
  double step(double x) {
    for (auto& b : stages) x = b.step(x);
    return x;
  }
};

// Sums of powers of a signal are kept in units of 2^exponent, so that no
// finite signal overflows them (the VDV of a signal with one sample of 1e80
// m/s^2 was infinite): the exponent grows once a value passes 2^100 units.
// Below that it stays 0, and every sum is what it was without it, bit for bit.
struct PowerScale {
  int exponent = 0;
  static constexpr int kHeadroom = 100;
  // v in the current units, after raising the exponent if v needs it (the
  // factor by which the squares held so far must then be multiplied: an
  // exact power of 2, or 1).
  double units(double v, double& square_factor) {
    square_factor = 1.0;
    const double a = std::abs(v);
    if (std::isfinite(a) && a > std::ldexp(1.0, exponent + kHeadroom)) {
      const int raised = std::ilogb(a);
      square_factor = std::ldexp(1.0, 2 * (exponent - raised));
      exponent = raised;
    }
    return exponent == 0 ? v : std::ldexp(v, -exponent);
  }
  double value(double in_units) const { return exponent == 0 ? in_units : std::ldexp(in_units, exponent); }
};

// The largest value of a sampled signal, each local maximum of its samples
// taken at the top of the parabola through it and its neighbours: the
// samples alone miss a smooth peak by up to (w dt)^2 / 8 (3e-3 for a
// weighted impulse's at 2 kHz), the parabola by a term in (w dt)^3.
struct PeakTracker {
  double peak = -std::numeric_limits<double>::infinity();
  double before = 0, last = 0;
  long seen = 0;
  void add(double v) {
    peak = std::max(peak, v);
    if (seen >= 2 && last >= before && last >= v) {
      const double curvature = 2.0 * last - before - v;
      if (curvature > 0.0) peak = std::max(peak, last + (before - v) * (before - v) / (8.0 * curvature));
    }
    before = last;
    last = v;
    ++seen;
  }
};

// Weighted-signal statistics over the window: RMS, VDV, the 1 s running RMS's
// maximum and the peak.
struct WeightedStats {
  double sum2 = 0, sum4 = 0, mtvv2 = 0, running2 = 0;  // sums in `scale`'s units
  PeakTracker peak;  // of |a_w|
  std::deque<double> last_second;  // squares over the last 1 s
  std::size_t per_second = 1;
  long count = 0;
  PowerScale scale;
  void add(double aw_mps2) {
    peak.add(std::abs(aw_mps2));
    double f = 1.0;
    const double aw = scale.units(aw_mps2, f);
    if (f != 1.0) {
      sum2 *= f;
      sum4 *= f * f;
      mtvv2 *= f;
      running2 *= f;
      for (double& s : last_second) s *= f;
    }
    const double a2 = aw * aw;
    sum2 += a2;
    sum4 += a2 * a2;
    ++count;
    last_second.push_back(a2);
    running2 += a2;
    if (last_second.size() > per_second) {
      running2 -= last_second.front();
      last_second.pop_front();
    }
    if (last_second.size() == per_second) mtvv2 = std::max(mtvv2, running2 / static_cast<double>(per_second));
  }
  void into(AxisMetrics& m, double dt) const {
    if (count == 0) return;
    m.aw_rms_mps2 = scale.value(std::sqrt(sum2 / static_cast<double>(count)));
    m.vdv_mps175 = scale.value(std::pow(sum4 * dt, 0.25));
    // A window shorter than 1 s: its RMS.
    m.mtvv_mps2 = last_second.size() < per_second ? m.aw_rms_mps2 : scale.value(std::sqrt(mtvv2));
    m.crest_factor = m.aw_rms_mps2 > 0.0 ? peak.peak / m.aw_rms_mps2 : 0.0;
  }
};

// A chain of analog sections as the sum of its modes, H(s) = sum r / (s - p)
// (every chain here is strictly proper, with simple poles, none of them a
// repeated real one), and its response
// to Dirac impulses in closed form: an impulse of area A at t_i adds
// A sum r e^(p (t - t_i)) to the output at every t >= t_i. The state z_p =
// sum over past impulses of A r e^(p (t - t_i)) steps by e^(p dt).
class ModalImpulses {
 public:
  ModalImpulses(const std::vector<AnalogSection>& sections, double dt) {
    using C = std::complex<double>;
    auto poly = [](double c2, double c1, double c0, C s) { return (c2 * s + c1) * s + c0; };
    for (std::size_t k = 0; k < sections.size(); ++k) {
      const AnalogSection& a = sections[k];
      std::vector<C> roots;
      if (a.d2 == 0.0) {
        roots.push_back(-a.d0 / a.d1);
      } else {
        const C disc = std::sqrt(C(a.d1 * a.d1 - 4.0 * a.d2 * a.d0));
        roots = {(-a.d1 + disc) / (2.0 * a.d2), (-a.d1 - disc) / (2.0 * a.d2)};
      }
      for (const C p : roots) {
        // A complex pair's second pole is the first's conjugate, and so are
        // its residue and its state (the areas are real): it is carried as
        // twice the first's real part.
        if (p.imag() < 0.0) continue;
        // r = N(p) / D'(p), D' at p the owning section's derivative times
        // the other sections' denominators.
        C num = 1.0, den = (2.0 * a.d2 * p + a.d1);
        for (std::size_t i = 0; i < sections.size(); ++i) {
          const AnalogSection& b = sections[i];
          num *= poly(b.c2, b.c1, b.c0, p);
          if (i != k) den *= poly(b.d2, b.d1, b.d0, p);
        }
        const double weight = p.imag() > 0.0 ? 2.0 : 1.0;
        poles_.push_back(p);
        residues_.push_back(weight * num / den);
        step_.push_back(std::exp(p * dt));
      }
    }
    z_.assign(poles_.size(), 0.0);
  }
  // Moves the state on by one step of dt.
  void step() {
    for (std::size_t m = 0; m < z_.size(); ++m) z_[m] *= step_[m];
  }
  // An impulse of `area` at `elapsed_s` (>= 0) before the state's instant.
  void add(double area, double elapsed_s) {
    for (std::size_t m = 0; m < z_.size(); ++m) z_[m] += area * residues_[m] * std::exp(poles_[m] * elapsed_s);
  }
  double output() const {
    double y = 0.0;
    for (const auto& z : z_) y += z.real();
    return y;
  }
  // The impulse response h(t) at t >= 0.
  double response(double t_s) const {
    double y = 0.0;
    for (std::size_t m = 0; m < poles_.size(); ++m) y += (residues_[m] * std::exp(poles_[m] * t_s)).real();
    return y;
  }

 private:
  std::vector<std::complex<double>> poles_, residues_, step_, z_;
};

constexpr int kLanczosLobes = 8;
constexpr double kInternalRate_hz = 2000.0;

double lanczos(double x) {
  if (x == 0.0) return 1.0;
  if (std::abs(x) >= kLanczosLobes) return 0.0;
  const double px = std::numbers::pi * x;
  return kLanczosLobes * std::sin(px) * std::sin(px / kLanczosLobes) / (px * px);
}

}  // namespace

std::complex<double> weighting_response(Weighting weighting, double frequency_hz) {
  return response(weighting_sections(weighting), frequency_hz);
}

std::complex<double> absorbed_power_response(double frequency_hz) {
  return response(absorbed_power_sections(), frequency_hz);
}

struct RideMeter::Impl {
  double rate_hz, window_start_s;
  int up;  // interpolation factor
  double internal_dt;
  std::vector<std::vector<double>> weights;  // per fraction m / up, taps k = -lobes+1 .. lobes
  std::deque<std::array<double, 2>> history;  // the last 2 lobes of input samples
  long inputs = 0, outputs = 0;
  double t0 = 0;
  Cascade wk, wd, power, legacy;
  // The impulses' share of each filter's output, in closed form, and the
  // impulses not yet reached by the emitted samples (t, dvz, dvx).
  ModalImpulses wk_impulses, wd_impulses, power_impulses, legacy_impulses;
  std::deque<std::array<double, 3>> pending;
  bool impulses = false;  // any impulse yet (until then the modes are idle)
  double power_h0 = 0, last_power = 0;  // the power filter's impulse response at 0+; its last output
  WeightedStats vertical, longitudinal;
  double power_sum = 0;  // in power_scale's units
  PeakTracker legacy_peak;
  PowerScale power_scale;
  long power_count = 0;

  Impl(double rate, double window)
      : rate_hz(rate), window_start_s(window), up(std::max(1, static_cast<int>(std::ceil(kInternalRate_hz / rate - 1e-9)))),
        internal_dt(1.0 / (rate * up)), wk(weighting_sections(Weighting::kWk), rate * up),
        wd(weighting_sections(Weighting::kWd), rate * up), power(absorbed_power_sections(), rate * up),
        legacy(legacy_lowpass_sections(), rate * up),
        wk_impulses(weighting_sections(Weighting::kWk), internal_dt),
        wd_impulses(weighting_sections(Weighting::kWd), internal_dt),
        power_impulses(absorbed_power_sections(), internal_dt),
        legacy_impulses(legacy_lowpass_sections(), internal_dt), power_h0(power_impulses.response(0.0)) {
    for (int m = 0; m < up; ++m) {
      std::vector<double> w;
      double sum = 0.0;
      for (int k = -kLanczosLobes + 1; k <= kLanczosLobes; ++k) w.push_back(lanczos(static_cast<double>(m) / up - k));
      for (double v : w) sum += v;
      for (double& v : w) v /= sum;  // exact at DC
      weights.push_back(std::move(w));
    }
    const auto per_second = static_cast<std::size_t>(std::llround(rate * up));
    vertical.per_second = longitudinal.per_second = std::max<std::size_t>(1, per_second);
  }

  // One sample at the internal rate.
  void emit(double az, double ax) {
    const double t = t0 + static_cast<double>(outputs) * internal_dt;
    double awz = wk.step(az), awx = wd.step(ax);
    double p = power.step(az / 0.3048);  // ft/s^2 in
    double l = legacy.step(az);
    ++outputs;
    // The absorbed-power filter's impulse response jumps at the impulse (H
    // has one pole more than zeros), so its square is integrated over the
    // sample's interval split there (power_jump), not from the sample alone:
    // that alone moved one impulse's power by up to 1.8 % with where it fell
    // between the 2 kHz samples.
    double power_jump = 0.0;
    if (impulses) {
      for (ModalImpulses* m : {&wk_impulses, &wd_impulses, &power_impulses, &legacy_impulses}) m->step();
      // Every impulse up to this instant, at its own instant.
      const double p_smooth = p;
      double before = power_impulses.output();  // the impulses' share at t of those already in the state
      while (!pending.empty() && pending.front()[0] <= t) {
        const auto [t_i, dvz, dvx] = pending.front();
        pending.pop_front();
        wk_impulses.add(dvz, t - t_i);
        wd_impulses.add(dvx, t - t_i);
        power_impulses.add(dvz / 0.3048, t - t_i);
        legacy_impulses.add(dvz, t - t_i);
        if (outputs > 1 && t - t_i < internal_dt) {
          // The interval [t - dt, t] split at t_i: the trapezoid of p^2 on each
          // side, the signal linear on each but for the jump, less the
          // trapezoid over the whole interval that the sum stands for.
          const double theta = 1.0 - (t - t_i) / internal_dt;
          const double p_end = p_smooth + power_impulses.output();
          const double p_minus = last_power + theta * (p_smooth + before - last_power);
          const double p_plus = p_minus + dvz / 0.3048 * power_h0;
          power_jump += theta * 0.5 * (last_power * last_power + p_minus * p_minus) +
                        (1.0 - theta) * 0.5 * (p_plus * p_plus + p_end * p_end) -
                        0.5 * (last_power * last_power + p_end * p_end);
          before = power_impulses.output();
        }
      }
      awz += wk_impulses.output();
      awx += wd_impulses.output();
      p += power_impulses.output();
      l += legacy_impulses.output();
    }
    last_power = p;
    if (t < window_start_s - 1e-9) return;
    vertical.add(awz);
    longitudinal.add(awx);
    double f = 1.0;
    const double pu = power_scale.units(p, f);
    power_sum = power_sum * f + pu * pu + (power_jump != 0.0 ? std::ldexp(power_jump, -2 * power_scale.exponent) : 0.0);
    ++power_count;
    legacy_peak.add(l);
  }

  // The input sample `lobes` behind the newest is now interpolable: it and
  // the `fractions` - 1 internal samples after it.
  void interpolate(int fractions) {
    // history holds inputs n - lobes + 1 .. n + lobes (padded at the start).
    for (int m = 0; m < fractions; ++m) {
      double az = 0.0, ax = 0.0;
      for (std::size_t k = 0; k < weights[m].size(); ++k) {
        az += weights[m][k] * history[k][0];
        ax += weights[m][k] * history[k][1];
      }
      emit(az, ax);
    }
    history.pop_front();
  }

  void add(double t, double az, double ax) {
    if (inputs++ == 0) {
      t0 = t;
      for (int k = 0; k < kLanczosLobes - 1; ++k) history.push_back({az, ax});  // held before the first
    }
    history.push_back({az, ax});
    if (static_cast<int>(history.size()) == 2 * kLanczosLobes) interpolate(up);
  }

  // Velocity mode (add_velocity): the velocity and time of the last call, the
  // impulses since, and the last two interval means, as (t, az, ax) at the
  // intervals' midpoints: each is compensated once the next is known.
  bool have_velocity = false, have_mean = false;
  double last_t = 0, last_vz = 0, last_vx = 0, jump_z = 0, jump_x = 0;
  std::array<double, 3> before{}, waiting{};

  // The mean of the acceleration over an interval is its value filtered by
  // the box of the interval, sin(w dt / 2) / (w dt / 2) = 1 - (w dt)^2 / 24 +
  // ...; the taps (-1, 26, -1) / 24 undo that to (w dt)^4 (1e-6 at 10 Hz and
  // 1 kHz) and keep the area of a pulse shorter than the interval.
  void add_compensated(const std::array<double, 3>& after) {
    add(waiting[0], waiting[1] - (after[1] - 2.0 * waiting[1] + before[1]) / 24.0,
        waiting[2] - (after[2] - 2.0 * waiting[2] + before[2]) / 24.0);
  }

  void add_velocity(double t, double vz, double vx) {
    if (have_velocity) {
      const double dt = t - last_t;
      const std::array<double, 3> mean{0.5 * (t + last_t), (vz - last_vz - jump_z) / dt, (vx - last_vx - jump_x) / dt};
      if (!have_mean) {
        before = mean;  // held before the first
      } else {
        add_compensated(mean);
        before = waiting;
      }
      waiting = mean;
      have_mean = true;
    }
    have_velocity = true;
    last_t = t;
    last_vz = vz;
    last_vx = vx;
    jump_z = jump_x = 0.0;
  }

  void flush() {
    if (have_mean) {  // the last mean, held beyond the end
      add_compensated(waiting);
      have_mean = false;
    }
    if (inputs == 0) return;
    const auto last = history.back();
    // The rest of the inputs, with the last sample held beyond the end, and
    // nothing after the last input's own instant.
    const long remaining = inputs - outputs / up;
    for (long r = 0; r < remaining; ++r) {
      while (static_cast<int>(history.size()) < 2 * kLanczosLobes) history.push_back(last);
      interpolate(r + 1 < remaining ? up : 1);
    }
  }
};

RideMeter::RideMeter(double sample_rate_hz, double window_start_s) {
  if (!(sample_rate_hz >= kMinRideSampleRate_hz) || !std::isfinite(sample_rate_hz))
    throw std::invalid_argument("a ride signal needs a sample rate of at least 400 Hz");
  impl_ = std::make_unique<Impl>(sample_rate_hz, window_start_s);
}
RideMeter::~RideMeter() = default;
RideMeter::RideMeter(RideMeter&&) noexcept = default;
RideMeter& RideMeter::operator=(RideMeter&&) noexcept = default;

void RideMeter::add(double t_s, double az_mps2, double ax_mps2) { impl_->add(t_s, az_mps2, ax_mps2); }

void RideMeter::add_velocity(double t_s, double vz_mps, double vx_mps) {
  if (impl_->inputs > 0 && !impl_->have_velocity) throw std::logic_error("a ride meter takes samples or velocities");
  impl_->add_velocity(t_s, vz_mps, vx_mps);
}

void RideMeter::add_impulse(double t_s, double dvz_mps, double dvx_mps) {
  if (!impl_->pending.empty() && t_s < impl_->pending.back()[0])
    throw std::invalid_argument("ride impulses must come in time order");
  impl_->pending.push_back({t_s, dvz_mps, dvx_mps});
  impl_->impulses = true;
  impl_->jump_z += dvz_mps;  // not in the next interval's mean (velocity mode)
  impl_->jump_x += dvx_mps;
}

RideMetrics RideMeter::finish() const {
  Impl done = *impl_;  // the flush pads a copy: the meter can go on
  done.flush();
  RideMetrics m;
  m.sample_rate_hz = done.rate_hz;
  m.duration_s = static_cast<double>(done.vertical.count) * done.internal_dt;
  done.vertical.into(m.vertical, done.internal_dt);
  done.longitudinal.into(m.longitudinal, done.internal_dt);
  if (done.power_count > 0) {
    // The mean square, back from the scale's units (squared: twice its exponent).
    m.vertical.absorbed_power_W =
        std::ldexp(done.power_sum / static_cast<double>(done.power_count), 2 * done.power_scale.exponent);
    m.vertical.peak_accel_g = done.legacy_peak.peak / kStandardGravity_mps2;
  }
  return m;
}

std::optional<RideSignalProblem> ride_signal_problem(const std::vector<double>& t) {
  const std::size_t n = t.size();
  if (n < 2) return RideSignalProblem{RideSignalProblem::kWholeSignal, "too few samples: " + std::to_string(n)};
  for (std::size_t k = 0; k < n; ++k) {
    if (!std::isfinite(t[k])) return RideSignalProblem{k, "t_s is not a finite number"};
    if (k >= 1 && !(t[k] > t[k - 1])) return RideSignalProblem{k, "t_s does not increase"};
  }
  // Uniform: every interval within kUniformSampling of the median interval,
  // relative to the interval alone (it used to allow 1e-9 |t| as well, so
  // that at Unix-time stamps a 1 s gap in a 1 kHz signal passed).
  std::vector<double> intervals(n - 1);
  for (std::size_t k = 1; k < n; ++k) intervals[k - 1] = t[k] - t[k - 1];
  std::vector<double> sorted = intervals;
  const std::size_t middle = (sorted.size() - 1) / 2;  // the lower median
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(middle), sorted.end());
  const double median_dt = sorted[middle];
  for (std::size_t k = 1; k < n; ++k)
    if (!(std::abs(intervals[k - 1] - median_dt) <= kUniformSampling * median_dt))
      return RideSignalProblem{k, "t_s is not uniformly sampled (an interval of " + std::to_string(intervals[k - 1]) +
                                      " s, the signal's " + std::to_string(median_dt) + " s)"};
  const double rate = static_cast<double>(n - 1) / (t.back() - t.front());
  if (!(rate >= kMinRideSampleRate_hz))
    return RideSignalProblem{RideSignalProblem::kWholeSignal,
                             "sampled at " + std::to_string(rate) + " Hz, below the " +
                                 std::to_string(static_cast<int>(kMinRideSampleRate_hz)) + " Hz the weightings need"};
  if (t.back() - t.front() < 1.0)
    return RideSignalProblem{RideSignalProblem::kWholeSignal,
                             "too few samples: " + std::to_string(n) + " cover less than the 1 s the running RMS needs"};
  return std::nullopt;
}

RideMetrics ride_metrics(const std::vector<double>& t, const std::vector<double>& az,
                         const std::vector<double>& ax, double settle_s, const std::vector<RideImpulse>& impulses) {
  if (az.size() != t.size() || (!ax.empty() && ax.size() != t.size()))
    throw std::invalid_argument("the accelerations must have as many samples as t_s");
  if (!(settle_s >= 0.0) || !std::isfinite(settle_s)) throw std::invalid_argument("the settling time must be >= 0 s");
  if (const auto p = ride_signal_problem(t)) throw std::invalid_argument(p->problem);
  if (t.back() - t.front() < settle_s + 1.0)
    throw std::invalid_argument("the signal's " + std::to_string(t.back() - t.front()) + " s leave less than the 1 s "
                                "the running RMS needs after the " + std::to_string(settle_s) + " s the filters settle for");
  for (std::size_t k = 0; k < impulses.size(); ++k) {
    const RideImpulse& i = impulses[k];
    if (!std::isfinite(i.t_s) || !std::isfinite(i.dvz_mps) || !std::isfinite(i.dvx_mps))
      throw std::invalid_argument("impulse " + std::to_string(k + 1) + " is not finite");
    if (i.t_s < t.front() || i.t_s > t.back())
      throw std::invalid_argument("impulse " + std::to_string(k + 1) + " at t = " + std::to_string(i.t_s) +
                                  " s lies outside the signal");
    if (k > 0 && i.t_s < impulses[k - 1].t_s)
      throw std::invalid_argument("impulse " + std::to_string(k + 1) + " comes before the one above it");
  }
  // The filters run from the first sample; the window opens once they have
  // settled (half an internal step early, so that the rounding of times far
  // from 0 cannot drop the sample on its edge).
  const double dt = (t.back() - t.front()) / static_cast<double>(t.size() - 1);
  RideMeter meter(1.0 / dt, t.front() + settle_s - 0.25 * std::min(dt, 1.0 / kInternalRate_hz));
  std::size_t next = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    meter.add(t[k], az[k], ax.empty() ? 0.0 : ax[k]);
    for (; next < impulses.size() && (k + 1 == t.size() || impulses[next].t_s < t[k + 1]); ++next)
      meter.add_impulse(impulses[next].t_s, impulses[next].dvz_mps, impulses[next].dvx_mps);
  }
  const RideMetrics m = meter.finish();
  for (const AxisMetrics* a : {&m.vertical, &m.longitudinal})
    for (double v : {a->aw_rms_mps2, a->vdv_mps175, a->mtvv_mps2, a->crest_factor, a->absorbed_power_W, a->peak_accel_g})
      if (!std::isfinite(v))
        throw std::invalid_argument("the accelerations are too large for the weighting filters (beyond 1e300 m/s^2)");
  return m;
}

}  // namespace trackride
