#include "trackride/equilibrium.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <set>
#include <string>

namespace trackride {
namespace {

// Residual accelerations [y'', psi'', alpha'' of airborne arms] at the state
// whose free coordinates are u = [y_c, psi, alpha of airborne arms].
class Residual {
 public:
  Residual(const Model& model, std::vector<double> y0, const std::vector<WheelMode>& modes)
      : model_(model), y_(std::move(y0)), modes_(modes), ev_(model.make_evaluation()) {
    for (int i = 0; i < model.wheel_count(); ++i)
      if (modes[i] == WheelMode::kAirborne) airborne_.push_back(i);
  }
  int size() const { return 2 + static_cast<int>(airborne_.size()); }
  Eigen::VectorXd unknowns() const {
    Eigen::VectorXd u(size());
    u(0) = y_[1];
    u(1) = y_[2];
    for (std::size_t k = 0; k < airborne_.size(); ++k)
      u(2 + k) = y_[kChassisStates + 2 * airborne_[k]];
    return u;
  }
  void set(const Eigen::VectorXd& u) {
    y_[1] = u(0);
    y_[2] = u(1);
    for (std::size_t k = 0; k < airborne_.size(); ++k) {
      y_[kChassisStates + 2 * airborne_[k]] = u(2 + k);
      y_[kChassisStates + 2 * airborne_[k] + 1] = 0.0;
    }
  }
  bool eval(const Eigen::VectorXd& u, Eigen::VectorXd& r) {
    set(u);
    if (!model_.evaluate(y_.data(), modes_, ev_)) return false;
    r.resize(size());
    r(0) = ev_.chassis_acc.y();
    r(1) = ev_.pitch_acc;
    for (std::size_t k = 0; k < airborne_.size(); ++k) r(2 + k) = ev_.wheels[airborne_[k]].alpha_acc;
    return r.allFinite();
  }
  const std::vector<double>& state() const { return y_; }
  const Evaluation& evaluation() const { return ev_; }

 private:
  const Model& model_;
  std::vector<double> y_;
  std::vector<WheelMode> modes_;
  Evaluation ev_;
  std::vector<int> airborne_;
};

// Damped Newton with a forward-difference Jacobian; returns the residual norm.
double newton_solve(Residual& res) {
  Eigen::VectorXd u = res.unknowns(), r, r_trial, u_trial;
  if (!res.eval(u, r)) throw std::runtime_error("static equilibrium: the start pose is infeasible");
  for (int it = 0; it < 60 && r.norm() > 1e-10; ++it) {
    Eigen::MatrixXd jac(res.size(), res.size());
    for (int k = 0; k < res.size(); ++k) {
      Eigen::VectorXd up = u;
      const double h = 1e-7 * std::max(1.0, std::abs(u(k)));
      up(k) += h;
      Eigen::VectorXd rp;
      if (!res.eval(up, rp)) throw std::runtime_error("static equilibrium: Jacobian failed");
      jac.col(k) = (rp - r) / h;
    }
    const Eigen::VectorXd step = jac.fullPivLu().solve(-r);
    double lambda = 1.0;
    bool accepted = false;
    for (int ls = 0; ls < 40 && !accepted; ++ls, lambda *= 0.5) {
      u_trial = u + lambda * step;
      accepted = res.eval(u_trial, r_trial) && r_trial.norm() < r.norm();
    }
    if (!accepted) break;
    u = u_trial;
    r = r_trial;
  }
  res.eval(u, r);
  return r.norm();
}

}  // namespace

InitialState static_equilibrium(const Model& model, double x_m, double vx_mps) {
  const VehicleParams& p = model.vehicle();
  const int n = model.wheel_count();
  InitialState s;
  s.y.assign(model.state_size(), 0.0);
  s.modes.assign(n, WheelMode::kContact);
  s.y[0] = x_m;
  s.y[3] = vx_mps;
  // First guess: level chassis, high enough that every arm at its free angle
  // reaches the trajectory from above.
  double y_c = -1e300;
  for (int i = 0; i < n; ++i) {
    const Vec2 w = p.p_CB_C[i] - p.arm_length_m * unit(p.arm_free_angle_rad);
    y_c = std::max(y_c, model.trajectory().at(x_m + w.x()).y_m - w.y());
  }
  s.y[1] = y_c;
  for (int i = 0; i < n; ++i) s.y[kChassisStates + 2 * i] = p.arm_free_angle_rad;

  // At speed the torsion dampers make this a non-symmetric complementarity
  // problem, which can have no consistent contact set (a wheel pressed when
  // held, pulled when loaded). Once a set repeats, held wheels stay held, so
  // the iteration ends; the integrator's switching rules take it from t = 0.
  std::set<std::vector<WheelMode>> seen;
  bool monotone = false;
  for (int round = 0; round <= 3 * n; ++round) {
    monotone = monotone || !seen.insert(s.modes).second;
    Residual res(model, s.y, s.modes);
    const double norm = newton_solve(res);
    s.y = res.state();
    const Evaluation& ev = res.evaluation();
    // At rest the only question is whether a wheel on the road is pressed
    // (contact) or would need a pull (held, zero load); whether a held wheel
    // then flies off is decided by the integrator's first settle at t = 0.
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev.wheels[i];
      if (s.modes[i] == WheelMode::kContact && w.load_N < 0.0) {
        s.modes[i] = WheelMode::kHeld;
        changed = true;
      } else if (!monotone && s.modes[i] == WheelMode::kHeld && w.contact_load_N > 0.0) {
        s.modes[i] = WheelMode::kContact;
        changed = true;
      }
    }
    if (!changed) {
      if (norm > 1e-8)
        throw std::runtime_error("static equilibrium not found: residual acceleration " +
                                 std::to_string(norm));
      // Arms on the road carry their kinematic angle and rate in y too.
      for (int i = 0; i < n; ++i) {
        s.y[kChassisStates + 2 * i] = ev.wheels[i].alpha_rad;
        s.y[kChassisStates + 2 * i + 1] = ev.wheels[i].alpha_rate_radps;
      }
      return s;
    }
  }
  throw std::runtime_error("static equilibrium: contact set did not settle");
}

double unstretched_band_length_m(const VehicleParams& vehicle) {
  const double extent = vehicle.half_length_m() + 1.0;
  auto flat = std::make_shared<Trajectory>(
      Trajectory::build(FlatRoad(0.0), vehicle.wheel_radius_m, -extent, extent, 0.01));
  Model model(vehicle, flat, 0.0, 0.0);
  model.prescribe_rear_tension(vehicle.track_pretension_N);
  const InitialState s = static_equilibrium(model, 0.0, 0.0);
  Evaluation ev = model.make_evaluation();
  model.evaluate(s.y.data(), s.modes, ev);
  double stretch = 0.0;  // sum T_k S_k / K_es
  for (std::size_t k = 0; k < ev.tension_N.size(); ++k)
    stretch += ev.tension_N[k] * ev.band.segment_m[k] / vehicle.track_axial_stiffness_N;
  return ev.band.total_m - stretch;
}

}  // namespace trackride
