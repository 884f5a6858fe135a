// Integrator stage, trackride's linearly implicit stepper (internal header):
// an additive Runge-Kutta pair of Kennedy & Carpenter (an explicit tableau
// and an L-stable, stiffly accurate ESDIRK with shared weights) on the split
//   f(y) = [f(y) - J (y - y_n)] + J (y - y_n),
// the first part explicit, the second implicit, with J the Jacobian of f in
// a few state columns (the velocities the track's regularised friction acts
// on, MODEL.md s13), by differences and kept over several steps. The
// implicit part is linear, so a stage costs one evaluation of f and one
// solve with I - h gamma J, whose few non-zero columns make it a small dense
// solve. Any J keeps the pair's order (each part is a smooth function of y
// within a step); a J near f's makes the explicit part non-stiff. Error
// control, advance and roots: runge_kutta.hpp; dense output: the quintic
// Hermite interpolant of y, y' and y'' at the step's ends (y'' by one more
// evaluation a step).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "trackride/runge_kutta.hpp"

namespace trackride {

/// An additive pair's coefficients: `stages` x `stages` row-major tables,
/// the explicit one strictly lower triangular, the implicit one lower with
/// its first row zero and gamma on the rest of its diagonal; b (order
/// `order`) and the embedded d (order - 1) shared by both.
struct ArkTableau {
  const char* name;
  int stages, order;
  const double* explicit_a;
  const double* implicit_a;
  const double* b;
  const double* d;
  double gamma() const { return implicit_a[stages + 1]; }
  /// Stage i's node c_i = sum_j a_ij.
  double node(int i) const;
  /// The widest gap between the nodes 0 = c_1, ..., c_s = 1 in order, as a
  /// fraction of the step: the stepper reads the switching functions at
  /// every stage, so they are sampled at least every this h.
  double largest_node_gap() const;
};

/// ARK4(3)7L[2]SA1 (Kennedy & Carpenter, Appl. Numer. Math. 136, 2019) and
/// ARK5(4)8L[2]SA (Appl. Numer. Math. 44, 2003).
const ArkTableau& ark437_tableau();
const ArkTableau& ark548_tableau();

class ImexArk final : public RungeKuttaStepper {
 public:
  struct Linearisation {
    /// The state components whose Jacobian columns the implicit part
    /// takes (distinct, in [0, n)); empty: the pair runs as its explicit
    /// tableau alone.
    std::vector<int> columns;
    /// A Jacobian is kept for at most this many accepted steps (>= 1), and
    /// renewed after an error test fails on an older one.
    int max_age_steps = 10;
  };

  ImexArk(int n, int n_roots, const Options& options, System& system, const ArkTableau& tableau);

  /// Takes effect now: the next step differences f in these columns.
  void set_linearisation(Linearisation linearisation);
  long jacobian_evaluations() const { return jacobians_; }
  /// The spectral radius of the implicit block J_cc (the columns' own rows)
  /// at the latest Jacobian, 1/s: the stiff rate an explicit method would
  /// have to step within (0 before the first Jacobian or without columns).
  double stiff_rate_per_s();

 private:
  bool step(double h) override;
  void interpolate(double theta, double* out) const override;
  void restarted() override {
    need_jacobian_ = true;
    a_ok_ = second_derivative(y_.data(), f_.data(), a_.data());
  }
  bool second_derivative(const double* y, const double* f, double* out);  // y'' = f'(y) f, one evaluation
  void difference_jacobian();  // J's columns at (y_, f_), one evaluation each

  const ArkTableau& tab_;
  Linearisation lin_;
  int m_ = 0;                          // columns taken
  Eigen::MatrixXd jac_;                // n x m: df/dy_c for c in lin_.columns
  Eigen::MatrixXd small_;              // m x m: I - h gamma J_cc
  Eigen::PartialPivLU<Eigen::MatrixXd> lu_;
  bool need_jacobian_ = true, jacobian_here_ = false;  // here: taken at the current y_
  int age_ = 0;                        // accepted steps since the Jacobian was taken
  long jacobians_ = 0;
  double stiff_rate_per_s_ = 0.0;
  bool stiff_rate_known_ = true;       // stiff_rate_per_s_ is the latest Jacobian's
  std::vector<double> stage_f_, stage_g_;  // per stage: f(Y_i) and J Z_i (stages x n)
  std::vector<double> r_, e_, ypert_, fpert_;
  Eigen::VectorXd rs_, zs_;
  std::vector<double> y0_, f0_;        // the last accepted step's start, for the interpolant
  std::vector<double> a0_, a_, a_next_;  // y'' there, at its end, and at a trial step's end
  bool a_ok_ = false;                  // a_ could be had
  bool quintic_ = false;               // the last step's extension is the quintic
  std::vector<double> g_stage_;        // g at a stage
  std::vector<int> dipped_;            // which g changed sign at some stage of the step
};

}  // namespace trackride
