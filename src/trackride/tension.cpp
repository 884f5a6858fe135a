#include "trackride/tension.hpp"

#include <algorithm>
#include <cmath>

namespace trackride {

void TensionWorkspace::resize(int wheels) {
  u.assign(wheels, 0.0);
  v.assign(wheels, 0.0);
  chain_p.assign(wheels + 2, 0.0);
  chain_q.assign(wheels + 2, 0.0);
}

bool forward_loads(const std::vector<WheelLoadTerms>& wheels, TensionWorkspace& ws) {
  const int n = static_cast<int>(wheels.size());
  // Unknowns T_1 and N_1..N_N. Every span tension is T_1 minus the road
  // friction taken out by the wheels behind it:
  //   T_k = T_1 - sum_{i<k} phi_i N_i (k <= N+1),  T_{N+2} = T_{N+1} - idler_jump.
  // Wheel rows (eq 19 with T_{i+1} = T_i - phi_i N_i, or N_i = 0 if unloaded):
  //   (b_i + c_i) (T_1 - sum_{j<i} phi_j N_j) + (a_i - c_i phi_i) N_i = -M_known,i.
  // With N = u - v T_1, forward substitution carries the friction taken out
  // so far, sum_{j<i} phi_j u_j and sum_{j<i} phi_j v_j.
  // Where the band rests on the ground before wheel i, the tension meeting
  // it is rho_in times the tension leaving the circle behind: -taken_u and
  // 1 + taken_v scale by rho.
  double taken_u = 0.0, taken_v = 0.0;
  for (int i = 0; i < n; ++i) {
    const WheelLoadTerms& w = wheels[i];
    if (w.rho_in != 1.0) {
      taken_u *= w.rho_in;
      taken_v = w.rho_in * taken_v + (w.rho_in - 1.0);
    }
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
  return true;
}

void load_response(const std::vector<WheelLoadTerms>& wheels, const std::vector<double>& moment_Nm,
                   std::vector<double>& response_N) {
  // forward_loads' u recursion for M_known = moment_Nm, with no given friction
  // and T_1 = 0: the loads are linear in the moments.
  double taken = 0.0;
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const WheelLoadTerms& w = wheels[i];
    taken *= w.rho_in;
    response_N[i] = w.loaded ? (-moment_Nm[i] + (w.b + w.c) * taken) / (w.a - w.c * w.phi) : 0.0;
    taken += w.loaded ? w.phi * response_N[i] : 0.0;
  }
}

void span_tensions(const std::vector<WheelLoadTerms>& wheels, const double* u, const double* v, bool given,
                   double p0, double q0, double* p_out, double* q_out) {
  double p = p0, q = q0;
  for (std::size_t i = 0; i < wheels.size(); ++i) {
    const WheelLoadTerms& w = wheels[i];
    p_out[i] = p;
    if (q_out) q_out[i] = q;
    p *= w.rho_in;
    q *= w.rho_in;
    if (w.loaded) {
      p -= w.phi * u[i];
      q += v ? w.phi * v[i] : 0.0;
    } else if (given) {
      p -= w.given_friction_N;
    }
  }
  p_out[wheels.size()] = p;
  if (q_out) q_out[wheels.size()] = q;
}

bool solve_tension_and_loads(const std::vector<WheelLoadTerms>& wheels, const BandPath& band,
                             const TensionInputs& in, TensionWorkspace& ws,
                             std::vector<double>& tension_N, std::vector<double>& load_N,
                             BandSlack& result) {
  return forward_loads(wheels, ws) && close_band_loop(wheels, band, in, ws, tension_N, load_N, result);
}

namespace {

// Eq 13 for T_1 with the band resting on the ground (rho and eq 13's
// weights per span, TensionInputs): sum_k w_k T_k = K_es (S - S_0), with
// every T_k = p_k + q_k T_1. NaN where singular.
double ground_eq13(const TensionInputs& in, const BandPath& band, const std::vector<double>& p,
                   const std::vector<double>& q) {
  const std::vector<double>& w = *in.weighted_segment_m;
  double a00 = 0.0, r0 = in.axial_stiffness_N * (band.total_m - in.unstretched_length_m);
  for (std::size_t k = 0; k < w.size(); ++k) {
    a00 += w[k] * q[k];
    r0 -= w[k] * p[k];
  }
  return std::abs(a00) > 0.0 ? r0 / a00 : std::nan("");
}

}  // namespace

bool close_band_loop(const std::vector<WheelLoadTerms>& wheels, const BandPath& band,
                     const TensionInputs& in, const TensionWorkspace& ws,
                     std::vector<double>& tension_N, std::vector<double>& load_N, BandSlack& result) {
  result = BandSlack{};
  const int n = static_cast<int>(wheels.size());
  double t1;
  if (in.prescribed_rear_tension_N) {
    t1 = *in.prescribed_rear_tension_N;
  } else {
    // Every span tension is affine in T_1, T_k = p_k + q_k T_1 (the top span
    // after the idler's jump, or the rear idler's with the drive at the front).
    std::vector<double>& p = ws.chain_p;
    std::vector<double>& q = ws.chain_q;
    span_tensions(wheels, ws.u.data(), ws.v.data(), true, 0.0, 1.0, p.data(), q.data());
    p[n + 1] = in.drive_at_front ? in.idler_jump_N : in.rho_front * p[n] - in.idler_jump_N;
    q[n + 1] = in.drive_at_front ? 1.0 : in.rho_front * q[n];
    if (in.weighted_segment_m) {
      t1 = ground_eq13(in, band, p, q);
      if (!std::isfinite(t1)) return false;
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
    // Unilateral band (docs/MODEL.md s8a): a span cannot push. Where eq
    // 13's T_1 would leave one in compression, the band is longer than its
    // path, eq 13 becomes the inequality sum T_k S_k / K_es >= S - S_0, and
    // the span that would be most compressed goes slack at T = 0 (T_1 =
    // -p_k / q_k, the largest such bound) with the excess length sagging in it.
    double lowest = t1;
    int slack = -1;
    for (int k = 0; k < n + 2; ++k)
      if (q[k] > 0.0 && -p[k] / q[k] > lowest) {
        lowest = -p[k] / q[k];
        slack = k;
      }
    if (slack >= 0) {
      t1 = lowest;
      result.span = slack;
    }
  }
  double t = t1;
  for (int i = 0; i < n; ++i) {
    tension_N[i] = t;
    load_N[i] = wheels[i].loaded ? ws.u[i] - ws.v[i] * t1 : 0.0;
    if (!std::isfinite(load_N[i])) return false;
    t *= wheels[i].rho_in;  // 1 unless the span before the wheel rests on the ground
    t -= wheels[i].loaded ? wheels[i].phi * load_N[i] : wheels[i].given_friction_N;
  }
  tension_N[n] = t;
  tension_N[n + 1] = in.drive_at_front ? t1 + in.idler_jump_N : in.rho_front * t - in.idler_jump_N;
  if (result.span >= 0) {
    // The material the slack span holds beyond its straight path: the
    // band's elastic stretch minus the stretch its path needs (eq 13's S - S_0).
    const std::vector<double>& weight = in.weighted_segment_m ? *in.weighted_segment_m : band.segment_m;
    double stretch_m = 0.0;
    for (int k = 0; k < n + 2; ++k) stretch_m += tension_N[k] * weight[k];
    result.length_m =
        std::max(0.0, stretch_m / in.axial_stiffness_N - (band.total_m - in.unstretched_length_m));
    // The slack span reads 0 exactly; a span equal to it (across an airborne
    // wheel, which takes out no friction) is slack too, and reads 0 rather
    // than the round-off of the chain.
    const double round_off_N = 1e-9 * *std::max_element(tension_N.begin(), tension_N.begin() + n + 2);
    for (int k = 0; k < n + 2; ++k)
      if (k == result.span || std::abs(tension_N[k]) <= round_off_N) tension_N[k] = 0.0;
  }
  return std::isfinite(t);
}

}  // namespace trackride
