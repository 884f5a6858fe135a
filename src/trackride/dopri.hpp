// Integrator stage, trackride's own stepper (internal header): the
// Dormand-Prince 5(4) pair with its free continuous extension, on a
// preallocated state, locating the sign changes of switching functions on
// that extension. No SUNDIALS vector operations and no separate root
// evaluations: the switching functions at a step's end come from its last
// stage (the pair is FSAL), and a root costs one evaluation per iteration.
#pragma once

#include <vector>

namespace trackride {

class Dopri5 {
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

  Dopri5(int n, int n_roots, const Options& options, System& system);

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

  long steps() const { return steps_; }
  long rejected_steps() const { return rejected_; }
  long rhs_evaluations() const { return rhs_calls_; }
  long root_iterations() const { return root_calls_; }
  double last_step_s() const { return h_; }

 private:
  bool step(double h);                       // one trial step from (t_, y_); true if accepted
  void interpolate(double theta, double* out) const;  // in the last accepted step
  bool eval(const double* y, double* dy);
  void locate_root();                        // within the last accepted step

  int n_, n_roots_;
  Options o_;
  System& sys_;
  double t_ = 0, h_ = 0;                     // current time and the next step size
  double t_prev_ = 0, h_prev_ = 0;           // the last accepted step
  std::vector<double> y_, k1_, k2_, k3_, k4_, k5_, k6_, k7_, ytmp_, ynew_, scale_;
  std::vector<double> r1_, r2_, r3_, r4_, r5_;  // continuous extension of the last step
  std::vector<double> g_, g_new_, g_trial_, g_a_, g_b_, y_trial_, dy_trial_;
  bool root_pending_ = false;
  double root_t_ = 0;
  std::vector<double> root_y_;
  std::vector<int> root_fired_;
  long steps_ = 0, rejected_ = 0, rhs_calls_ = 0, root_calls_ = 0;
};

}  // namespace trackride
