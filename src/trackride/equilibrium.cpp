#include "trackride/equilibrium.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <limits>
#include <set>
#include <string>

namespace trackride {
namespace {

// Residual accelerations [y'', psi'', alpha'' of integrated arms] at the
// state whose free coordinates are u = [y_c, psi, alpha of integrated arms].
// Airborne arms are sought at rest; penalty arms keep the rate they have (at
// speed on a slope the wheel follows the road).
class Residual {
 public:
  Residual(const Model& model, std::vector<double> y0, const std::vector<WheelMode>& modes)
      : model_(model), y_(std::move(y0)), modes_(modes), ev_(model.make_evaluation()) {
    for (int i = 0; i < model.wheel_count(); ++i)
      if (modes[i] == WheelMode::kAirborne || modes[i] == WheelMode::kPenalty) airborne_.push_back(i);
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
      if (modes_[airborne_[k]] == WheelMode::kAirborne) y_[kChassisStates + 2 * airborne_[k] + 1] = 0.0;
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

std::string format_g(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.3g", v);
  return text;
}

struct NewtonOutcome {
  double residual_norm;
  int blocked_wheel;  ///< a wheel that could not reach the road on the way, or -1
  /// The residual that round-off in the unknowns alone leaves, about
  /// 100 eps |J| |u|: very stiff torsion bars (1e12 N m/rad) or a very light
  /// vehicle put it above any fixed tolerance.
  double round_off_floor = 0;
};

// Damped Newton with a forward-difference Jacobian. Stops early when every
// trial step is blocked by a wheel that cannot reach the road, and names it.
NewtonOutcome newton_solve(Residual& res) {
  Eigen::VectorXd u = res.unknowns(), r, r_trial, u_trial;
  if (!res.eval(u, r)) return {std::numeric_limits<double>::infinity(), res.evaluation().unreachable_wheel};
  double floor = 0.0;
  for (int it = 0; it < 60 && r.norm() > std::max(1e-10, floor); ++it) {
    Eigen::MatrixXd jac(res.size(), res.size());
    for (int k = 0; k < res.size(); ++k) {
      Eigen::VectorXd up = u;
      const double h = 1e-7 * std::max(1.0, std::abs(u(k)));
      up(k) += h;
      Eigen::VectorXd rp;
      if (!res.eval(up, rp)) {
        const int blocked = res.evaluation().unreachable_wheel;
        res.eval(u, r);  // leave the state at u, not at the failed probe
        return {r.norm(), blocked, floor};
      }
      jac.col(k) = (rp - r) / h;
    }
    floor = 100.0 * std::numeric_limits<double>::epsilon() * jac.lpNorm<Eigen::Infinity>() *
            std::max(1.0, u.lpNorm<Eigen::Infinity>());
    const Eigen::VectorXd step = jac.fullPivLu().solve(-r);
    double lambda = 1.0;
    bool accepted = false;
    int blocked = -1;
    for (int ls = 0; ls < 40 && !accepted; ++ls, lambda *= 0.5) {
      u_trial = u + lambda * step;
      const bool feasible = res.eval(u_trial, r_trial);
      if (!feasible && blocked < 0) blocked = res.evaluation().unreachable_wheel;
      accepted = feasible && r_trial.norm() < r.norm();
    }
    if (!accepted) {
      res.eval(u, r);
      return {r.norm(), blocked, floor};
    }
    u = u_trial;
    r = r_trial;
  }
  res.eval(u, r);
  return {r.norm(), -1, floor};
}

// A level chassis where the arm at its free angle just touches the road for
// the wheel needing the lowest (`low`: every other arm reaches by swinging
// up, none stretches down) or the highest chassis (every wheel clear above).
InitialState level_guess(const Model& model, double x_m, double vx_mps, bool low) {
  const VehicleParams& p = model.vehicle();
  const int n = model.wheel_count();
  InitialState s;
  s.y.assign(model.state_size(), 0.0);
  s.modes.assign(n, WheelMode::kContact);
  s.y[0] = x_m;
  s.y[3] = vx_mps;
  double y_c = low ? 1e300 : -1e300;
  for (int i = 0; i < n; ++i) {
    const Vec2 w = p.p_CB_C[i] + p.arm_vector(i, p.law(i).arm_free_angle_rad);
    const double touching = model.trajectory().at(x_m + w.x()).y_m - w.y();
    y_c = low ? std::min(y_c, touching) : std::max(y_c, touching);
  }
  s.y[1] = y_c;
  for (int i = 0; i < n; ++i) s.y[kChassisStates + 2 * i] = p.law(i).arm_free_angle_rad;
  return s;
}

// Newton on y_c, psi (and free arms) from `s`, with the contact set updated
// between solves until it is consistent.
InitialState solve_from(const Model& model, InitialState s) {
  const VehicleParams& p = model.vehicle();
  const int n = model.wheel_count();
  // At rest a wheel that eq 19 would have pulled hangs free (alpha'' = 0).
  // At speed the torsion dampers make this a non-symmetric complementarity
  // problem: a freed wheel can hang into the road while in contact it would
  // be pulled. Such a wheel is held (touching at zero load); whether it flies
  // off is decided by the integrator's first settle at t = 0. Once a contact
  // set repeats, held wheels stay held, so the iteration ends.
  std::set<std::vector<WheelMode>> seen;
  std::vector<bool> freed(n, false);
  bool monotone = false;
  for (int round = 0; round <= 4 * n + 4; ++round) {
    monotone = monotone || !seen.insert(s.modes).second;
    Residual res(model, s.y, s.modes);
    const NewtonOutcome outcome = newton_solve(res);
    const double norm = outcome.residual_norm;
    s.y = res.state();
    if (outcome.blocked_wheel >= 0) {
      // That arm cannot reach the road from where the chassis is heading: it
      // hangs free, starting at its free angle.
      const int i = outcome.blocked_wheel;
      s.modes[i] = WheelMode::kAirborne;
      s.y[kChassisStates + 2 * i] = p.law(i).arm_free_angle_rad;
      s.y[kChassisStates + 2 * i + 1] = 0.0;
      freed[i] = true;
      continue;
    }
    const Evaluation& ev = res.evaluation();
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev.wheels[i];
      WheelMode next = s.modes[i];
      if (s.modes[i] == WheelMode::kContact && w.load_N < 0.0) {
        next = WheelMode::kAirborne;
        s.y[kChassisStates + 2 * i] = w.alpha_rad;  // from where it was, on the road
        s.y[kChassisStates + 2 * i + 1] = 0.0;
        freed[i] = true;
      } else if (s.modes[i] == WheelMode::kAirborne && w.gap_m < 0.0) {
        next = freed[i] ? WheelMode::kHeld : WheelMode::kContact;
      } else if (!monotone && s.modes[i] == WheelMode::kHeld && w.contact_load_N > 0.0) {
        next = WheelMode::kContact;
      }
      changed = changed || next != s.modes[i];
      s.modes[i] = next;
    }
    if (!changed) {
      if (norm > std::max(1e-8, outcome.round_off_floor))
        throw std::runtime_error("static equilibrium not found: residual acceleration " +
                                 format_g(norm) + " (round-off alone leaves " + format_g(outcome.round_off_floor) + ")");
      // Damped Newton from a level chassis can end at a balance no vehicle
      // stands in (found on the ISO road: pitch 1.19 rad, an arm at -1.84
      // rad, on the rear wheel and its band alone), which the run stops on
      // at once; the next start is tried instead.
      if (!(std::abs(s.y[2]) < kMaxPitch_rad))
        throw std::runtime_error("static equilibrium found pitched " + format_g(s.y[2]) + " rad");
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

// Lets the vehicle settle at rest with the chassis damping raised twentyfold:
// the dynamics find a rest state and its contact set where Newton from a
// level chassis does not.
InitialState relaxed_at_rest(const Model& model, double x_m, const std::atomic<int>* stop) {
  VehicleParams damped = model.vehicle();
  damped.damping_y_Ns_per_m = 20.0 * damped.damping_y_Ns_per_m + 1e5;
  damped.damping_pitch_Nms_per_rad = 20.0 * damped.damping_pitch_Nms_per_rad + 1e5;
  damped.damping_x_Ns_per_m = 20.0 * damped.damping_x_Ns_per_m + 1e5;
  const Model settling(damped, model.trajectory_ptr(), 0.0, model.unstretched_band_length_m());
  InitialState start = level_guess(settling, x_m, 0.0, false);
  start.y[1] += 0.02;  // set down from just above the road: the wheels hang, then land
  for (int i = 0; i < model.wheel_count(); ++i) start.modes[i] = WheelMode::kAirborne;
  SolverOptions settle;
  settle.stop_signal = stop;  // a stop signal ends the settling as it ends a run
  const RunResult r = simulate(settling, start, 3.0, 3.0, settle);
  InitialState s{r.samples.back().y, r.samples.back().modes, ""};
  for (int k = 3; k < kChassisStates; ++k) s.y[k] = 0.0;
  for (int i = 0; i < model.wheel_count(); ++i) s.y[kChassisStates + 2 * i + 1] = 0.0;
  return s;
}

// The traditional model's start: the reduced model's equilibrium (the
// trajectory is the rigid-road limit), then Newton on y_c, psi and every arm
// with the wheels pressed into the road by the penalty force.
InitialState settle_penalty_contact(const Model& model, InitialState s) {
  // The penalty force is zero, and its derivative one-sided, at zero
  // penetration: start Newton with each loaded wheel pressed in by load / k
  // (an arm turned by dalpha lowers its wheel centre by l cos(theta) dalpha).
  Evaluation ev = model.make_evaluation();
  if (!model.evaluate(s.y.data(), s.modes, ev))
    throw std::runtime_error("static equilibrium: the reduced start state is infeasible");
  const double l = model.vehicle().arm_length_m;
  for (int i = 0; i < model.wheel_count(); ++i) {
    const WheelState& w = ev.wheels[i];
    const double press_m = w.load_N / model.penalty_contact().stiffness_N_per_m;
    s.y[kChassisStates + 2 * i] += press_m / (l * std::max(w.arm.cos_theta, 0.2));
  }
  s.modes.assign(model.wheel_count(), WheelMode::kPenalty);
  Residual res(model, s.y, s.modes);
  const NewtonOutcome outcome = newton_solve(res);
  // Round-off in k delta at k = 1e9 N/m leaves about 1e-8 rad/s^2 on the
  // arms; 1e-6 moves nothing visibly over a run.
  if (outcome.residual_norm < 1e-6) {
    s.y = res.state();
    s.method += ", penalty contact settled";
  } else {
    // At speed on short waves the reduced start has wheels held or hanging
    // with rates the road imposes; with the penalty law's one-sided damping
    // there may be no quasi-steady state. Start pressed in as above: the
    // transient is what the amplitude window (amplitude_after_s) excludes.
    s.method += ", penalty contact pressed in (not settled)";
  }
  return s;
}

InitialState reduced_equilibrium(const Model& model, double x_m, double vx_mps, const std::atomic<int>* stop) {
  try {
    InitialState s = solve_from(model, level_guess(model, x_m, vx_mps, true));
    s.method = "at speed";
    return s;
  } catch (const std::runtime_error&) {
  }
  InitialState relaxed = relaxed_at_rest(model, x_m, stop);
  relaxed.y[3] = vx_mps;
  try {
    InitialState s = solve_from(model, relaxed);
    s.method = "relaxed, at speed";
    return s;
  } catch (const std::runtime_error&) {
  }
  relaxed.y[3] = 0.0;
  InitialState s = solve_from(model, relaxed);  // throws if there is none even at rest
  s.y[3] = vx_mps;
  s.method = "relaxed, at rest";
  return s;
}

}  // namespace

InitialState static_equilibrium(const Model& model, double x_m, double vx_mps, const std::atomic<int>* stop) {
  InitialState s = reduced_equilibrium(model, x_m, vx_mps, stop);
  return model.penalty_wheels() ? settle_penalty_contact(model, std::move(s)) : s;
}

}  // namespace trackride
