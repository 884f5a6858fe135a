// Integrator stage, trackride's own explicit stepper (internal header): the
// Dormand-Prince 5(4) pair with its free continuous extension of order 4
// (error control, advance and roots: runge_kutta.hpp). The pair is FSAL:
// the last stage is f at the step's end, where the switching functions are
// read.
#pragma once

#include <vector>

#include "trackride/runge_kutta.hpp"

namespace trackride {

class Dopri5 final : public RungeKuttaStepper {
 public:
  Dopri5(int n, int n_roots, const Options& options, System& system);

  /// h |lambda| of the last accepted step, |lambda| estimated as
  /// |f(Y7) - f(Y6)| / |Y7 - Y6| (stages 6 and 7 share the node 1; Hairer &
  /// Wanner, Solving ODEs II, IV.2): near kStabilityBoundary, the step is
  /// held by stability rather than accuracy.
  double stiffness() const { return stiffness_; }
  /// Where DOPRI5's region of absolute stability meets the negative real
  /// axis: h |lambda| = 3.3.
  static constexpr double kStabilityBoundary = 3.3;

 private:
  bool step(double h) override;
  void interpolate(double theta, double* out) const override;

  std::vector<double> k2_, k3_, k4_, k5_, k6_, ytmp_, e_;
  std::vector<double> r1_, r2_, r3_, r4_, r5_;  // continuous extension of the last step
  double stiffness_ = 0.0;
};

}  // namespace trackride
