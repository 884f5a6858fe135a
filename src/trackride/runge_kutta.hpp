// Integrator stage, internal: what trackride's own one-step methods share
// (dopri.hpp's explicit Dormand-Prince pair, imex.hpp's linearly implicit
// additive pairs): the error test and step-size control, the driver's
// advance to an output time or a stop time, and the location of switching
// functions' sign changes on the method's continuous extension. No SUNDIALS
// vector operations and no separate root evaluations: the switching
// functions at a step's end come from the evaluation there, and a root costs
// one evaluation per iteration.
#pragma once

#include <vector>

namespace trackride {

class RungeKuttaStepper {
 public:
  /// What the stepper integrates: an autonomous y' = f(y) with switching
  /// functions g(y).
  class System {
   public:
    virtual ~System() = default;
    /// f at y; false when y cannot be evaluated (the step is cut).
    virtual bool rhs(const double* y, double* ydot) = 0;
    /// g at the state of the last successful rhs() call (called only when
    /// there are switching functions).
    virtual void roots(double* g) = 0;
  };

  struct Options {
    double rtol = 1e-6, atol = 1e-8;  ///< per component: |e_k| <= scale_k (atol + rtol |y_k|)
    double max_step_s = 0.005;
    long max_steps = 2000000;         ///< over the stepper's life
    double root_tolerance_s = 1e-9;   ///< roots are located to this width
  };

  enum class Outcome { kReached, kRoot };

  virtual ~RungeKuttaStepper() = default;

  /// (Re)starts at (t, y): f and g are evaluated there; the last accepted
  /// step size is kept (no ramp). `tolerance_scale` (size n, or empty for
  /// all 1) multiplies each component's tolerance. Throws SolverError when f
  /// cannot be evaluated at y.
  void restart(double t, const double* y, const std::vector<double>& tolerance_scale);

  /// Integrates toward t_out (<= t_stop, which no step passes). kReached:
  /// y and t hold the state at t_out (from the continuous extension).
  /// kRoot: some g_k crossed from + to - first; y and t hold the state just
  /// past the crossing (within root_tolerance_s) and `fired` (size n_roots)
  /// marks which. Throws SolverError on failure.
  Outcome advance(double t_out, double t_stop, double* y, double& t, int* fired);

  /// After restart() at the state just past a crossing: each g_r flagged
  /// (size n_roots) that the restart's evaluation reads above 0 reads 0, so
  /// that the first step does not find the same crossing again. The crossing
  /// is located to within g's rounding, and a re-evaluation (eq 18's
  /// iteration from another warm start) may land on either side of it.
  void mark_crossed(const int* flags);

  /// The next step's size, s: a method handed a run over (integrator.cpp's
  /// "auto") starts with the step its predecessor would take. Before
  /// restart(), which keeps it.
  void set_step_size(double h) { h_ = h; }

  long steps() const { return steps_; }
  long rejected_steps() const { return rejected_; }
  long rhs_evaluations() const { return rhs_calls_; }
  long root_iterations() const { return root_calls_; }
  double next_step_s() const { return h_; }

 protected:
  /// `order`: the order q of the propagated solution; the error estimate
  /// is O(h^q), so the step changes by err^(-1/q).
  RungeKuttaStepper(int n, int n_roots, const Options& options, System& system, int order);

  /// One trial step of size h from (t_, y_), with f_ = f(y_). On success it
  /// fills ynew_ and fnew_ = f(ynew_) (g_new_ too, from that evaluation) and
  /// returns accept(h, err); otherwise reject(h, factor).
  virtual bool step(double h) = 0;
  /// The state at t_prev_ + theta h_prev_, theta in [0, 1], in the last
  /// accepted step.
  virtual void interpolate(double theta, double* out) const = 0;
  /// After restart() has evaluated f_ at the new y_.
  virtual void restarted() {}

  /// f at y, counted; false when the system refuses y or f is not finite.
  bool eval(const double* y, double* dy);
  /// The RMS norm of the error estimate `e` (already times h) against the
  /// tolerances at y_ and ynew_.
  double error_norm(const double* e) const;
  bool reject(double h, double factor);
  /// The step factor after an error test that failed with norm err.
  double rejection_factor(double err) const;
  /// Takes the step to ynew_ (err <= 1), sizes the next and locates any
  /// switch in it; always true.
  bool accept(double h, double err);

  int n_, n_roots_;
  Options o_;
  System& sys_;
  double t_ = 0, h_ = 0;             // current time and the next step size
  double t_prev_ = 0, h_prev_ = 0;   // the last accepted step
  std::vector<double> y_, f_;        // the state at t_ and f there
  std::vector<double> ynew_, fnew_;  // a trial step's end and f there
  std::vector<double> g_, g_new_;    // g at y_ and at ynew_

 private:
  void locate_root();  // within the last accepted step

  double exponent_;  // 1 / order
  std::vector<double> scale_, ytmp_, ftmp_;
  std::vector<double> g_trial_, g_a_, g_b_, y_trial_, dy_trial_;
  bool root_pending_ = false;
  double root_t_ = 0;
  std::vector<double> root_y_;
  std::vector<int> root_fired_;
  long steps_ = 0, rejected_ = 0, rhs_calls_ = 0, root_calls_ = 0;
};

}  // namespace trackride
