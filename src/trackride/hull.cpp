// Hull stage: the belly's contact with the road (docs/MODEL.md s8d). The
// belly, a polyline fixed to the chassis, is sampled every kHullSpacing_m;
// each sample below the road pushes back along the road's normal with the
// compliant wheels' penalty law per metre of belly (s8c), and takes Coulomb
// friction regularised as eq 9's.
#include <algorithm>
#include <cmath>

#include "trackride/dynamics.hpp"

namespace trackride {

void Model::hull_stage(const ChassisMotion& chassis, Evaluation& ev) const {
  ev.hull_force = Vec2{0.0, 0.0};
  ev.hull_moment_Nm = ev.hull_dissipated_W = ev.hull_penetration_m = 0.0;
  if (!hull_road_ || !vehicle_.hull) return;
  const VehicleParams::Hull& hull = *vehicle_.hull;
  for (std::size_t k = 1; k < hull.belly_C.size(); ++k) {
    const Vec2 a = chassis.r_c + chassis.rotation * hull.belly_C[k - 1];
    const Vec2 b = chassis.r_c + chassis.rotation * hull.belly_C[k];
    // Samples at the middles of equal pieces no longer than kHullSpacing_m,
    // each standing for its piece's length: every metre of belly counts once.
    const double length = (b - a).norm();
    const int pieces = std::max(1, static_cast<int>(std::ceil(length / kHullSpacing_m)));
    const double piece_m = length / pieces;
    for (int j = 0; j < pieces; ++j) {
      const Vec2 p = a + ((j + 0.5) / pieces) * (b - a);
      const RoadSample road = hull_road_->at(p.x());
      const double depth = road.y_m - p.y();  // vertical, below the road: > 0
      if (!(depth > 0.0)) continue;
      const Vec2 normal = Vec2{-road.slope, 1.0}.normalized();
      const Vec2 tangent{normal.y(), -normal.x()};
      const double penetration = depth * normal.y();
      const Vec2 v = chassis.v_c + chassis.psi_dot * perp(p - chassis.r_c);
      const double rate = -normal.dot(v);  // penetration rate (the road is fixed)
      const double normal_N = std::max(
          0.0, piece_m * (hull.stiffness_N_per_m2 * penetration + hull.damping_Ns_per_m2 * rate));
      const double slip = v.dot(tangent);
      const double friction_N =
          -hull.friction_coefficient * normal_N * friction_tanh(slip / vehicle_.friction_slip_speed_mps);
      const Vec2 f = normal_N * normal + friction_N * tangent;
      ev.hull_force += f;
      ev.hull_moment_Nm += cross(p - chassis.r_c, f);
      // Power taken: the damping's share of the normal force, and the friction.
      const double spring_N = std::min(normal_N, piece_m * hull.stiffness_N_per_m2 * penetration);
      ev.hull_dissipated_W += (normal_N - spring_N) * rate - friction_N * slip;
      ev.hull_penetration_m = std::max(ev.hull_penetration_m, penetration);
    }
  }
}

}  // namespace trackride
