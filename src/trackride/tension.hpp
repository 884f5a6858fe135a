// Track-tension stage: eqs 3, 12, 13 and 19 solved together for the span
// tensions and the road-wheel loads (a linear system of size N + 1).
#pragma once

#include <optional>
#include <vector>

#include "trackride/band.hpp"

namespace trackride {

/// What one road wheel contributes to the system. Moments are k-components
/// (counter-clockwise positive) about the wheel's pivot B_i, in N m.
struct WheelLoadTerms {
  bool loaded = false;  ///< true: load N_i unknown (eq 19); false: road force given
  double a = 0;         ///< moment of the road force per newton of load (eq 11), m
  double phi = 0;       ///< road friction per newton of load, F_f = phi N (eq 9 regularised)
  double b = 0;         ///< moment of the rear span's tension per newton (eq 14), m
  double c = 0;         ///< moment of the front span's tension per newton (eq 14), m
  double m_known = 0;   ///< torsion bar plus weight moment, M_tb + M_G (eqs 6, 7), N m
  double given_friction_N = 0;  ///< unloaded wheels: road friction along t already known (0 for
                                ///< an airborne wheel, the penalty contact's in the full model)
  /// Tension meeting this wheel per newton leaving the circle behind it: 1
  /// unless the band rests on the ground in between (ground.hpp, rho).
  double rho_in = 1.0;
};

struct TensionInputs {
  double axial_stiffness_N = 0;     ///< K_es
  double unstretched_length_m = 0;  ///< S_0
  /// Across the idler (eq 12 corrected): T_{N+1} - T_{N+2} with the idler at
  /// the front, T_{N+2} - T_1 with it at the rear (drive_at_front).
  double idler_jump_N = 0;
  std::optional<double> prescribed_rear_tension_N;  ///< replaces eq 13 by T_1 = value
  bool drive_at_front = false;      ///< sprocket at circle N+1, idler at circle 0
  /// Where the band rests on the ground (ground.hpp): eq 13's weight of each
  /// span per newton leaving its rear circle (N + 2 entries; the top span's
  /// is its segment_m), and the tension meeting the front circle per newton
  /// leaving the last wheel. Null: every span is straight and eq 13 weighs
  /// BandPath::segment_m.
  const std::vector<double>* weighted_segment_m = nullptr;
  double rho_front = 1.0;
};

/// Preallocated storage so that the per-step solve does not allocate.
struct TensionWorkspace {
  /// The loads as affine functions of the rear tension, N_i = u_i - v_i T_1
  /// (N); v_i per newton of T_1.
  std::vector<double> u, v;
  /// Scratch of the eq 13 solve where the band rests on the ground (N + 2).
  mutable std::vector<double> chain_p, chain_q;
  void resize(int wheels);
};

/// Which span of the unilateral band is slack after a solve, and the length
/// of band it holds beyond its straight path (its sag).
struct BandSlack {
  int span = -1;         ///< BandPath span index, -1 when every span is taut
  double length_m = 0;   ///< sum T_k S_k / K_es - (S - S_0) >= 0
};

/// Band tension balance, with spans numbered as in BandPath (span 0 = paper's
/// segment 1): across wheel i the element balance gives
/// T_{i+1} = T_i - F_f,i (eq 3 corrected); across the idler
/// T_{N+2} = T_{N+1} - idler_jump (eq 12 corrected, front idler) or
/// T_{N+2} = T_1 + idler_jump (rear idler, front drive); eq 13 closes the loop.
/// A wheel that is not loaded takes out its given_friction_N instead.
/// The band is unilateral: where eq 13 would leave a span in compression,
/// T_1 rises until the most compressed span carries T = 0 and is slack
/// (`slack`); with a prescribed T_1 it is taken as given.
/// Writes tension_N (N + 2 spans, every one >= 0 unless T_1 is prescribed)
/// and load_N (N wheels, 0 where not loaded).
/// The wheel rows form a lower-triangular block (a wheel's tensions depend only
/// on the loads behind it) whose rows below the diagonal are rank one,
/// L_ij = -(b_i + c_i) phi_j, bordered by the T_1 column and the eq 13 row: the
/// solve is two O(N) forward substitutions and one scalar Schur complement.
/// Returns false when the system is singular.
bool solve_tension_and_loads(const std::vector<WheelLoadTerms>& wheels, const BandPath& band,
                             const TensionInputs& inputs, TensionWorkspace& ws,
                             std::vector<double>& tension_N, std::vector<double>& load_N,
                             BandSlack& slack);

/// solve_tension_and_loads in its two steps, for callers that change the
/// loads' dependence on T_1 in between (the wheel inertia on the road,
/// dynamics.cpp). First the wheel rows: ws.u and ws.v (N_i = u_i - v_i T_1)
/// by forward substitution; false when a row is singular.
bool forward_loads(const std::vector<WheelLoadTerms>& wheels, TensionWorkspace& ws);
/// Then the loop: T_1 from eq 13 or the slack rule, and every tension and
/// load from ws.u and ws.v as they stand.
bool close_band_loop(const std::vector<WheelLoadTerms>& wheels, const BandPath& band,
                     const TensionInputs& inputs, const TensionWorkspace& ws,
                     std::vector<double>& tension_N, std::vector<double>& load_N, BandSlack& slack);
/// Span k's tension where it leaves its rear circle, as p_k + q_k T_1
/// (k = 0 .. N), for loads N_i = u_i - v_i T_1 of the loaded wheels (v null:
/// 0) starting from p_0 + q_0 T_1, through eq 3 and each wheel's rho_in; the
/// unloaded wheels take out their given friction where `given` is true.
/// q_out may be null.
void span_tensions(const std::vector<WheelLoadTerms>& wheels, const double* u, const double* v, bool given,
                   double p0, double q0, double* p_out, double* q_out);
/// How the loads of the loaded wheels (at T_1 = 0) change with extra moments
/// `moment_Nm` (N m, per wheel, on top of M_known): linear, response_N per
/// wheel (0 for unloaded ones). Call after forward_loads has checked the rows.
void load_response(const std::vector<WheelLoadTerms>& wheels, const std::vector<double>& moment_Nm,
                   std::vector<double>& response_N);

}  // namespace trackride
