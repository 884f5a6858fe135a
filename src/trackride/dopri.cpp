#include "trackride/dopri.hpp"

#include <algorithm>
#include <cmath>

#include "trackride/integrator.hpp"  // SolverError

namespace trackride {
namespace {

// Dormand & Prince (1980), the RK5(4)7FM pair; dense output of order 4
// (Hairer, Norsett & Wanner, Solving ODEs I, II.6, and their DOPRI5 code).
// The system is autonomous, so the nodes c_i (1/5, 3/10, 4/5, 8/9, 1, 1) do
// not appear.
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                 a76 = 11.0 / 84;
// Error estimate: y5 - y4.
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
constexpr double d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799,
                 d4 = -10690763975.0 / 1880347072, d5 = 701980252875.0 / 199316789632,
                 d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;
// Step-size control: safety factor and the bounds of one change.
constexpr double kSafety = 0.9, kMinFactor = 0.2, kMaxFactor = 5.0;

}  // namespace

Dopri5::Dopri5(int n, int n_roots, const Options& options, System& system)
    : n_(n), n_roots_(n_roots), o_(options), sys_(system) {
  for (auto* v : {&y_, &k1_, &k2_, &k3_, &k4_, &k5_, &k6_, &k7_, &ytmp_, &ynew_, &scale_, &r1_, &r2_, &r3_,
                  &r4_, &r5_, &y_trial_, &dy_trial_, &root_y_})
    v->assign(n, 0.0);
  for (auto* v : {&g_, &g_new_, &g_trial_, &g_a_, &g_b_}) v->assign(n_roots, 0.0);
  root_fired_.assign(n_roots, 0);
}

bool Dopri5::eval(const double* y, double* dy) {
  ++rhs_calls_;
  if (!sys_.rhs(y, dy)) return false;
  for (int k = 0; k < n_; ++k)
    if (!std::isfinite(dy[k])) return false;
  return true;
}

void Dopri5::restart(double t, const double* y, const std::vector<double>& tolerance_scale) {
  t_ = t_prev_ = t;
  h_prev_ = 0.0;
  root_pending_ = false;
  std::copy(y, y + n_, y_.begin());
  if (tolerance_scale.empty())
    std::fill(scale_.begin(), scale_.end(), 1.0);
  else
    scale_ = tolerance_scale;
  if (!eval(y_.data(), k1_.data())) throw SolverError(t, "the state cannot be evaluated at a restart");
  if (n_roots_ > 0) sys_.roots(g_.data());
  if (h_ > 0.0) return;  // a restart keeps the last step size: no ramp
  // First start: Hairer's initial step (an explicit Euler probe).
  double d0 = 0, d1n = 0;
  for (int k = 0; k < n_; ++k) {
    const double sk = scale_[k] * (o_.atol + o_.rtol * std::abs(y_[k]));
    d0 += (y_[k] / sk) * (y_[k] / sk);
    d1n += (k1_[k] / sk) * (k1_[k] / sk);
  }
  d0 = std::sqrt(d0 / n_);
  d1n = std::sqrt(d1n / n_);
  double h0 = (d0 < 1e-5 || d1n < 1e-5) ? 1e-6 : 0.01 * d0 / d1n;
  h0 = std::min(h0, o_.max_step_s);
  for (int k = 0; k < n_; ++k) ytmp_[k] = y_[k] + h0 * k1_[k];
  double h1 = h0;
  if (eval(ytmp_.data(), k2_.data())) {
    double d2 = 0;
    for (int k = 0; k < n_; ++k) {
      const double sk = scale_[k] * (o_.atol + o_.rtol * std::abs(y_[k]));
      d2 += ((k2_[k] - k1_[k]) / sk) * ((k2_[k] - k1_[k]) / sk);
    }
    d2 = std::sqrt(d2 / n_) / h0;
    const double dm = std::max(d1n, d2);
    h1 = dm <= 1e-15 ? std::max(1e-6, 1e-3 * h0) : std::pow(0.01 / dm, 0.2);
  }
  h_ = std::min({100.0 * h0, h1, o_.max_step_s});
}

bool Dopri5::step(double h) {
  const double* y = y_.data();
  auto stage = [&](double* out, auto&& combine) {
    for (int k = 0; k < n_; ++k) ytmp_[k] = y[k] + h * combine(k);
    return eval(ytmp_.data(), out);
  };
  auto reject = [&](double factor) {
    ++rejected_;
    h_ = h * factor;
    return false;
  };
  // A stage that cannot be evaluated (an arm off its curve): a shorter step.
  if (!stage(k2_.data(), [&](int k) { return a21 * k1_[k]; })) return reject(0.25);
  if (!stage(k3_.data(), [&](int k) { return a31 * k1_[k] + a32 * k2_[k]; })) return reject(0.25);
  if (!stage(k4_.data(), [&](int k) { return a41 * k1_[k] + a42 * k2_[k] + a43 * k3_[k]; })) return reject(0.25);
  if (!stage(k5_.data(), [&](int k) { return a51 * k1_[k] + a52 * k2_[k] + a53 * k3_[k] + a54 * k4_[k]; }))
    return reject(0.25);
  if (!stage(k6_.data(), [&](int k) {
        return a61 * k1_[k] + a62 * k2_[k] + a63 * k3_[k] + a64 * k4_[k] + a65 * k5_[k];
      }))
    return reject(0.25);
  for (int k = 0; k < n_; ++k)
    ynew_[k] = y[k] + h * (a71 * k1_[k] + a73 * k3_[k] + a74 * k4_[k] + a75 * k5_[k] + a76 * k6_[k]);
  if (!eval(ynew_.data(), k7_.data())) return reject(0.25);
  if (n_roots_ > 0) sys_.roots(g_new_.data());  // FSAL: the system is evaluated at ynew now
  double err = 0.0;
  for (int k = 0; k < n_; ++k) {
    const double e = h * (e1 * k1_[k] + e3 * k3_[k] + e4 * k4_[k] + e5 * k5_[k] + e6 * k6_[k] + e7 * k7_[k]);
    const double sk = scale_[k] * (o_.atol + o_.rtol * std::max(std::abs(y[k]), std::abs(ynew_[k])));
    err += (e / sk) * (e / sk);
  }
  err = std::sqrt(err / n_);
  if (!(err <= 1.0)) return reject(std::max(kMinFactor, kSafety * std::pow(std::max(err, 1e-10), -0.2)));
  // Accepted: the continuous extension of this step, then move on.
  for (int k = 0; k < n_; ++k) {
    const double diff = ynew_[k] - y[k];
    const double bspl = h * k1_[k] - diff;
    r1_[k] = y[k];
    r2_[k] = diff;
    r3_[k] = bspl;
    r4_[k] = diff - h * k7_[k] - bspl;
    r5_[k] = h * (d1 * k1_[k] + d3 * k3_[k] + d4 * k4_[k] + d5 * k5_[k] + d6 * k6_[k] + d7 * k7_[k]);
  }
  t_prev_ = t_;
  h_prev_ = h;
  t_ += h;
  y_.swap(ynew_);
  k1_.swap(k7_);
  ++steps_;
  const double factor = err == 0.0 ? kMaxFactor : std::min(kMaxFactor, kSafety * std::pow(err, -0.2));
  h_ = h * std::max(kMinFactor, factor);
  bool crossed = false;
  for (int r = 0; r < n_roots_; ++r) crossed = crossed || (g_[r] > 0.0 && g_new_[r] <= 0.0);
  if (crossed) locate_root();
  g_.swap(g_new_);
  return true;
}

void Dopri5::interpolate(double theta, double* out) const {
  const double theta1 = 1.0 - theta;
  for (int k = 0; k < n_; ++k)
    out[k] = r1_[k] + theta * (r2_[k] + theta1 * (r3_[k] + theta * (r4_[k] + theta1 * r5_[k])));
}

// The earliest + to - crossing of any g_r in the step just taken, by the
// Illinois variant of the secant method on the continuous extension, to
// root_tolerance_s. g at the step's start is g_, at its end g_new_.
void Dopri5::locate_root() {
  double ta = 0.0, tb = 1.0, fa = 1.0, fb = 1.0;
  g_a_ = g_;
  g_b_ = g_new_;
  root_y_ = y_;  // the step's end, unless a trial point brackets the crossing
  int kept = 0;  // +1: ta was kept last time, -1: tb was
  const double width = o_.root_tolerance_s / h_prev_;
  while (tb - ta > width) {
    double theta = tb;
    for (int r = 0; r < n_roots_; ++r)
      if (g_a_[r] > 0.0 && g_b_[r] <= 0.0)
        theta = std::min(theta, ta + (tb - ta) * (g_a_[r] * fa) / (g_a_[r] * fa - g_b_[r] * fb));
    theta = std::clamp(theta, ta + 0.5 * width, tb - 0.5 * width);
    interpolate(theta, y_trial_.data());
    ++root_calls_;
    if (!eval(y_trial_.data(), dy_trial_.data()))
      throw SolverError(t_prev_ + theta * h_prev_, "the state cannot be evaluated while locating a switch");
    sys_.roots(g_trial_.data());
    bool crossed = false;
    for (int r = 0; r < n_roots_; ++r) crossed = crossed || (g_a_[r] > 0.0 && g_trial_[r] <= 0.0);
    if (crossed) {
      tb = theta;
      g_b_.swap(g_trial_);
      fb = 1.0;
      root_y_ = y_trial_;
      if (kept == 1) fa *= 0.5;  // ta kept twice: halve its weight (Illinois)
      kept = 1;
    } else {
      ta = theta;
      g_a_.swap(g_trial_);
      fa = 1.0;
      if (kept == -1) fb *= 0.5;
      kept = -1;
    }
  }
  for (int r = 0; r < n_roots_; ++r) root_fired_[r] = g_a_[r] > 0.0 && g_b_[r] <= 0.0;
  root_t_ = t_prev_ + tb * h_prev_;
  root_pending_ = true;
}

Dopri5::Outcome Dopri5::advance(double t_out, double t_stop, double* y, double& t, int* fired) {
  for (;;) {
    if (root_pending_ && root_t_ <= t_out) {
      root_pending_ = false;
      std::copy(root_y_.begin(), root_y_.end(), y);
      std::copy(root_fired_.begin(), root_fired_.end(), fired);
      t = root_t_;
      return Outcome::kRoot;
    }
    if (t_out <= t_) {
      if (t_out == t_ || h_prev_ == 0.0)
        std::copy(y_.begin(), y_.end(), y);
      else
        interpolate((t_out - t_prev_) / h_prev_, y);
      t = t_out;
      return Outcome::kReached;
    }
    if (steps_ + rejected_ >= o_.max_steps)
      throw SolverError(t_, "solver.max_steps (" + std::to_string(o_.max_steps) + ") reached");
    for (int tries = 0;; ++tries) {
      double h = std::min(h_, o_.max_step_s);
      const bool to_stop = t_ + h >= t_stop - 1e-12 * std::max(1.0, std::abs(t_stop));
      if (to_stop) h = t_stop - t_;
      if (h <= 1e-14 * std::max(1.0, std::abs(t_)) || tries > kMaxErrorTestFailures)  // as SUNDIALS
        throw SolverError(t_, "the step size fell to " + std::to_string(h) + " s: the error test or the "
                                  "right-hand side failed repeatedly");
      if (step(h)) {
        if (to_stop) t_ = t_stop;  // exactly, whatever the rounding of t_ + h
        break;
      }
    }
  }
}

}  // namespace trackride
