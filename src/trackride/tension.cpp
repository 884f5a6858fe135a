#include "trackride/tension.hpp"

#include <cmath>

namespace trackride {

void TensionWorkspace::resize(int wheels) {
  u.assign(wheels, 0.0);
  v.assign(wheels, 0.0);
}

bool solve_tension_and_loads(const std::vector<WheelLoadTerms>& wheels, const BandPath& band,
                             const TensionInputs& in, TensionWorkspace& ws,
                             std::vector<double>& tension_N, std::vector<double>& load_N) {
  const int n = static_cast<int>(wheels.size());
  // Unknowns T_1 and N_1..N_N. Every span tension is T_1 minus the road
  // friction taken out by the wheels behind it:
  //   T_k = T_1 - sum_{i<k} phi_i N_i (k <= N+1),  T_{N+2} = T_{N+1} - idler_jump.
  // Wheel rows (eq 19 with T_{i+1} = T_i - phi_i N_i, or N_i = 0 if unloaded):
  //   (b_i + c_i) (T_1 - sum_{j<i} phi_j N_j) + (a_i - c_i phi_i) N_i = -M_known,i.
  // With N = u - v T_1, forward substitution carries the friction taken out
  // so far, sum_{j<i} phi_j u_j and sum_{j<i} phi_j v_j.
  double taken_u = 0.0, taken_v = 0.0;
  for (int i = 0; i < n; ++i) {
    const WheelLoadTerms& w = wheels[i];
    if (w.loaded) {
      const double bc = w.b + w.c;
      const double diagonal = w.a - w.c * w.phi;
      if (!(std::abs(diagonal) > 0.0)) return false;
      ws.u[i] = (-w.m_known + bc * taken_u) / diagonal;
      ws.v[i] = (bc + bc * taken_v) / diagonal;
    } else {
      ws.u[i] = ws.v[i] = 0.0;
    }
    taken_u += w.loaded ? w.phi * ws.u[i] : w.given_friction_N;
    taken_v += w.phi * ws.v[i];
  }
  double t1;
  if (in.prescribed_rear_tension_N) {
    t1 = *in.prescribed_rear_tension_N;
  } else {
    // Eq 13: sum_k T_k S_k / K_es = S - S_0, i.e.
    //   S T_1 - sum_i phi_i tail_i N_i = K_es (S - S_0) + idler_jump S_{N+2},
    // tail_i the length of the spans ahead of wheel i.
    // With the drive at the front the top span follows the rear idler,
    // T_{N+2} = T_1 + jump, and no wheel's friction reaches it.
    const double top = band.segment_m[n + 1];
    double a00 = band.total_m;
    double r0 = in.axial_stiffness_N * (band.total_m - in.unstretched_length_m) +
                (in.drive_at_front ? -1.0 : 1.0) * in.idler_jump_N * top;
    double tail = in.drive_at_front ? band.total_m - top : band.total_m;
    for (int i = 0; i < n; ++i) {
      tail -= band.segment_m[i];
      if (!wheels[i].loaded) {
        r0 += wheels[i].given_friction_N * tail;
        continue;
      }
      const double a0i = -wheels[i].phi * tail;
      a00 -= a0i * ws.v[i];
      r0 -= a0i * ws.u[i];
    }
    if (!(std::abs(a00) > 0.0)) return false;
    t1 = r0 / a00;
  }
  double t = t1;
  for (int i = 0; i < n; ++i) {
    tension_N[i] = t;
    load_N[i] = wheels[i].loaded ? ws.u[i] - ws.v[i] * t1 : 0.0;
    if (!std::isfinite(load_N[i])) return false;
    t -= wheels[i].loaded ? wheels[i].phi * load_N[i] : wheels[i].given_friction_N;
  }
  tension_N[n] = t;
  tension_N[n + 1] = in.drive_at_front ? t1 + in.idler_jump_N : t - in.idler_jump_N;
  return std::isfinite(t);
}

}  // namespace trackride
