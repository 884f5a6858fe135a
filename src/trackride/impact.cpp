#include "trackride/impact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/LU>

namespace trackride {

double free_arm_rate(const Model& model, const std::vector<double>& y, int i) {
  return y[kChassisStates + 2 * i + 1] + model.vehicle().sense(i) * y[5];
}

double arm_rate_on_branch(const Model& model, const Evaluation& ev, int i, double slope) {
  const WheelState& w = ev.wheels[i];
  ArmOnTrajectory arm = w.arm;
  arm.centre.slope = slope;
  arm.reach = arm.cos_theta + model.vehicle().sense(i) * slope * arm.sin_theta;
  if (!(arm.reach > 1e-9)) return std::numeric_limits<double>::quiet_NaN();
  return arm_rate_on_trajectory(arm, w.v_B, model.vehicle().arm_length_m);
}

std::vector<double> apply_impact(const Model& model, const std::vector<StruckWheel>& struck,
                                 const std::vector<WheelMode>& modes, std::vector<double>& y, Evaluation& ev) {
  const VehicleParams& p = model.vehicle();
  const int n = model.wheel_count();
  if (!model.evaluate(y.data(), modes, ev)) return {};
  // The wheels the impact acts on: the struck ones, and with the inertia
  // kept the others on the road too (their arms' momenta must follow the
  // chassis's jump), each with its rate before.
  // e_k: the rate a wheel on the road turns at per chassis velocity.
  std::vector<int> hit;
  std::vector<double> rate_before;
  std::vector<ChassisAcc> e;
  const ChassisAcc u{y[3], y[4], y[5]};  // chassis velocities before
  const Vec2 r_c{y[0], y[1]};
  for (int i = 0; i < n; ++i) {
    const auto s = std::find_if(struck.begin(), struck.end(), [i](const StruckWheel& w) { return w.wheel == i; });
    const bool on_road = modes[i] == WheelMode::kContact || modes[i] == WheelMode::kHeld;
    if (s == struck.end() && !(on_road && model.wheel_inertia_on_road())) continue;
    hit.push_back(i);
    e.push_back(arm_chassis_gain(ev.wheels[i], r_c, p.arm_length_m));
    rate_before.push_back(s != struck.end() ? s->rate_before_radps : e.back().dot(u));
  }
  std::vector<double> impulse_Ns(n, 0.0);
  if (hit.empty()) return impulse_Ns;
  const int k_count = static_cast<int>(hit.size());
  const double j_w = p.arm_inertia_kgm2();
  // Per unit normal impulse P_k on wheel k (eqs 1, 2 and 5 integrated over
  // the impact): the chassis velocities jump by du_k = (n / m, r_CG x n / J)
  // and the arm's rate by sense (r_BG x n) / J_w. After the impact the arm
  // turns at the trajectory's rate, theta_dot = e_k . u (eq 18 once
  // differentiated, s5), so
  //   J_w (e_k . (u + sum_j P_j du_j) - theta_dot_k^-) = sense (r_BG x n) P_k.
  std::vector<ChassisAcc> du(k_count);
  Eigen::VectorXd rhs(k_count);
  for (int k = 0; k < k_count; ++k) {
    const WheelState& w = ev.wheels[hit[k]];
    du[k] = chassis_response(p, r_c, w.p_G, w.normal);
    rhs(k) = j_w * (rate_before[k] - e[k].dot(u));
  }
  Eigen::MatrixXd a(k_count, k_count);
  for (int k = 0; k < k_count; ++k) {
    const WheelState& w = ev.wheels[hit[k]];
    for (int j = 0; j < k_count; ++j) a(k, j) = j_w * e[k].dot(du[j]);
    a(k, k) -= p.sense(hit[k]) * cross(w.p_G - w.p_B, w.normal);
  }
  const Eigen::VectorXd impulse = a.partialPivLu().solve(rhs);
  if (!impulse.allFinite()) return {};
  ChassisAcc jump = ChassisAcc::Zero();
  for (int k = 0; k < k_count; ++k) {
    jump += impulse(k) * du[k];
    impulse_Ns[hit[k]] = impulse(k);
  }
  y[3] += jump.x();
  y[4] += jump.y();
  y[5] += jump.z();
  // A free arm's hinge carries no moment: its own rate theta_dot = alpha_dot
  // + sense psi_dot keeps through the chassis's jump (with the wheel inertia
  // on the road, s11b; the paper's model keeps alpha_dot, as it did).
  if (model.wheel_inertia_on_road())
    for (int i = 0; i < n; ++i)
      if (modes[i] == WheelMode::kAirborne) y[kChassisStates + 2 * i + 1] -= p.sense(i) * jump.z();
  return impulse_Ns;
}

}  // namespace trackride
