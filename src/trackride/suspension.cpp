// Suspension stage: each road-wheel station's moment on its arm from its
// torsion bar, stops, rotary damper and shock (docs/MODEL.md s18a). Every
// element is a function of the arm angle alpha and its rate alone, so its
// moment is the generalised force of its potential or its dissipation in
// alpha, and its reaction on the chassis is carried by the arm's equation.
#include <cmath>

#include "trackride/vehicle.hpp"

namespace trackride {

std::pair<double, double> VehicleParams::shock_length_m(int wheel, double alpha_rad) const {
  const Shock& shock = *law(wheel).shock;
  const Vec2 r = arm_vector(wheel, alpha_rad) - shock.p_BA_C;  // A -> W
  // dW/dalpha = l_e (sense sin alpha, -cos alpha).
  const Vec2 dw = arm_length_m * Vec2{sense(wheel) * std::sin(alpha_rad), -std::cos(alpha_rad)};
  const double length = r.norm();
  return {length, r.dot(dw) / length};
}

double VehicleParams::suspension_moment_Nm(int wheel, double alpha_rad, double alpha_rate_radps) const {
  const StationSuspension& s = law(wheel);
  // Eq 6: the bar about its free angle, and its linear damping.
  double m = -s.torsion_stiffness_Nm_per_rad * (alpha_rad - s.arm_free_angle_rad) -
             s.torsion_damping_Nms_per_rad * alpha_rate_radps;
  if (alpha_rad < s.bump_stop_angle_rad) m += s.bump_stop_stiffness_Nm_per_rad * (s.bump_stop_angle_rad - alpha_rad);
  if (alpha_rad > s.rebound_stop_angle_rad && s.rebound_stop_stiffness_Nm_per_rad > 0.0)
    m -= s.rebound_stop_stiffness_Nm_per_rad * (alpha_rad - s.rebound_stop_angle_rad);
  m -= s.rotary_damper_Nm.at(alpha_rate_radps);
  if (s.shock) {
    // Virtual work: the shock's force F along A - W does -F dL/dalpha per
    // radian, at the extension rate dL/dalpha alpha'.
    const double lever_m = shock_length_m(wheel, alpha_rad).second;
    m -= s.shock->force_N.at(lever_m * alpha_rate_radps) * lever_m;
  }
  return m;
}

double VehicleParams::suspension_dissipation_W(int wheel, double alpha_rad, double alpha_rate_radps) const {
  const StationSuspension& s = law(wheel);
  double p = s.torsion_damping_Nms_per_rad * alpha_rate_radps * alpha_rate_radps +
             s.rotary_damper_Nm.at(alpha_rate_radps) * alpha_rate_radps;
  if (s.shock) {
    const double v = shock_length_m(wheel, alpha_rad).second * alpha_rate_radps;
    p += s.shock->force_N.at(v) * v;
  }
  return p;
}

}  // namespace trackride
