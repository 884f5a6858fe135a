#include "trackride/runge_kutta.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "trackride/integrator.hpp"  // SolverError, kMaxErrorTestFailures

namespace trackride {
namespace {

// Step-size control: safety factor and the bounds of one change.
constexpr double kSafety = 0.9, kMinFactor = 0.2, kMaxFactor = 5.0;

}  // namespace

RungeKuttaStepper::RungeKuttaStepper(int n, int n_roots, const Options& options, System& system, int order)
    : n_(n), n_roots_(n_roots), o_(options), sys_(system), exponent_(1.0 / order) {
  for (auto* v : {&y_, &f_, &ynew_, &fnew_, &scale_, &ytmp_, &ftmp_, &y_trial_, &dy_trial_, &root_y_})
    v->assign(n, 0.0);
  for (auto* v : {&g_, &g_new_, &g_trial_, &g_a_, &g_b_}) v->assign(n_roots, 0.0);
  root_fired_.assign(n_roots, 0);
}

bool RungeKuttaStepper::eval(const double* y, double* dy) {
  ++rhs_calls_;
  if (!sys_.rhs(y, dy)) return false;
  for (int k = 0; k < n_; ++k)
    if (!std::isfinite(dy[k])) return false;
  return true;
}

double RungeKuttaStepper::error_norm(const double* e) const {
  double sum = 0.0;
  for (int k = 0; k < n_; ++k) {
    const double sk = scale_[k] * (o_.atol + o_.rtol * std::max(std::abs(y_[k]), std::abs(ynew_[k])));
    sum += (e[k] / sk) * (e[k] / sk);
  }
  return std::sqrt(sum / n_);
}

void RungeKuttaStepper::restart(double t, const double* y, const std::vector<double>& tolerance_scale) {
  t_ = t_prev_ = t;
  h_prev_ = 0.0;
  root_pending_ = false;
  std::copy(y, y + n_, y_.begin());
  if (tolerance_scale.empty())
    std::fill(scale_.begin(), scale_.end(), 1.0);
  else
    scale_ = tolerance_scale;
  if (!eval(y_.data(), f_.data())) throw SolverError(t, "the state cannot be evaluated at a restart");
  if (n_roots_ > 0) sys_.roots(g_.data());
  restarted();
  if (h_ > 0.0) return;  // a restart keeps the last step size: no ramp
  // First start: Hairer's initial step (an explicit Euler probe; Solving
  // ODEs I, II.4).
  double d0 = 0, d1 = 0;
  for (int k = 0; k < n_; ++k) {
    const double sk = scale_[k] * (o_.atol + o_.rtol * std::abs(y_[k]));
    d0 += (y_[k] / sk) * (y_[k] / sk);
    d1 += (f_[k] / sk) * (f_[k] / sk);
  }
  d0 = std::sqrt(d0 / n_);
  d1 = std::sqrt(d1 / n_);
  double h0 = (d0 < 1e-5 || d1 < 1e-5) ? 1e-6 : 0.01 * d0 / d1;
  h0 = std::min(h0, o_.max_step_s);
  for (int k = 0; k < n_; ++k) ytmp_[k] = y_[k] + h0 * f_[k];
  double h1 = h0;
  if (eval(ytmp_.data(), ftmp_.data())) {
    double d2 = 0;
    for (int k = 0; k < n_; ++k) {
      const double sk = scale_[k] * (o_.atol + o_.rtol * std::abs(y_[k]));
      d2 += ((ftmp_[k] - f_[k]) / sk) * ((ftmp_[k] - f_[k]) / sk);
    }
    d2 = std::sqrt(d2 / n_) / h0;
    const double dm = std::max(d1, d2);
    h1 = dm <= 1e-15 ? std::max(1e-6, 1e-3 * h0) : std::pow(0.01 / dm, exponent_);
  }
  h_ = std::min({100.0 * h0, h1, o_.max_step_s});
}

void RungeKuttaStepper::mark_crossed(const int* flags) {
  for (int r = 0; r < n_roots_; ++r)
    if (flags[r]) g_[r] = std::min(g_[r], 0.0);
}

bool RungeKuttaStepper::reject(double h, double factor) {
  ++rejected_;
  h_ = h * factor;
  return false;
}

bool RungeKuttaStepper::accept(double h, double err) {
  t_prev_ = t_;
  h_prev_ = h;
  t_ += h;
  y_.swap(ynew_);
  f_.swap(fnew_);
  ++steps_;
  const double factor = err == 0.0 ? kMaxFactor : std::min(kMaxFactor, kSafety * std::pow(err, -exponent_));
  h_ = h * std::max(kMinFactor, factor);
  bool crossed = false;
  for (int r = 0; r < n_roots_; ++r) crossed = crossed || (g_[r] > 0.0 && g_new_[r] <= 0.0);
  if (crossed) locate_root();
  g_.swap(g_new_);
  return true;
}

double RungeKuttaStepper::rejection_factor(double err) const {
  return std::max(kMinFactor, kSafety * std::pow(std::max(err, 1e-10), -exponent_));
}

// The earliest + to - crossing of any g_r in the step just taken, by the
// Illinois variant of the secant method on the continuous extension, to
// root_tolerance_s. g at the step's start is g_, at its end g_new_.
void RungeKuttaStepper::locate_root() {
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

RungeKuttaStepper::Outcome RungeKuttaStepper::advance(double t_out, double t_stop, double* y, double& t,
                                                      int* fired) {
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
