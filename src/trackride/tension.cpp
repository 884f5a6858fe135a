#include "trackride/tension.hpp"

#include <cmath>

namespace trackride {

void TensionWorkspace::resize(int wheels) {
  matrix.setZero(wheels + 1, wheels + 1);
  rhs.setZero(wheels + 1);
  solution.setZero(wheels + 1);
  lu = Eigen::PartialPivLU<Eigen::MatrixXd>(wheels + 1);
}

bool solve_tension_and_loads(const std::vector<WheelLoadTerms>& wheels, const BandPath& band,
                             const TensionInputs& in, TensionWorkspace& ws,
                             std::vector<double>& tension_N, std::vector<double>& load_N) {
  const int n = static_cast<int>(wheels.size());
  const int spans = n + 2;
  // Unknowns z = [T_1, N_1 .. N_N]. Every span tension is T_1 minus the road
  // friction taken out by the wheels behind it:
  //   T_k = T_1 - sum_{i<k} phi_i N_i (k <= N+1),  T_{N+2} = T_{N+1} - idler_jump.
  auto& A = ws.matrix;
  auto& r = ws.rhs;
  A.setZero();
  if (in.prescribed_rear_tension_N) {
    A(0, 0) = 1.0;
    r(0) = *in.prescribed_rear_tension_N;
  } else {
    // Eq 13: sum_k T_k S_k / K_es = S - S_0.
    A(0, 0) = band.total_m;
    double tail = band.total_m;  // sum of S_k over spans after wheel i
    for (int i = 0; i < n; ++i) {
      tail -= band.segment_m[i];
      A(0, i + 1) = -wheels[i].phi * tail;
    }
    r(0) = in.axial_stiffness_N * (band.total_m - in.unstretched_length_m) +
           in.idler_jump_N * band.segment_m[spans - 1];
  }
  for (int i = 0; i < n; ++i) {
    const WheelLoadTerms& w = wheels[i];
    if (!w.loaded) {
      A(i + 1, i + 1) = 1.0;
      r(i + 1) = 0.0;
      continue;
    }
    // Eq 19: a N_i + b T_i + c T_{i+1} + M_known = 0 with T_{i+1} = T_i - phi_i N_i.
    const double bc = w.b + w.c;
    A(i + 1, 0) = bc;
    for (int j = 0; j < i; ++j) A(i + 1, j + 1) = -bc * wheels[j].phi;
    A(i + 1, i + 1) = w.a - w.c * w.phi;
    r(i + 1) = -w.m_known;
  }
  ws.lu.compute(A);
  ws.solution.noalias() = ws.lu.solve(r);
  const auto& z = ws.solution;
  if (!z.allFinite()) return false;
  double t = z(0);
  for (int i = 0; i < n; ++i) {
    tension_N[i] = t;
    load_N[i] = wheels[i].loaded ? z(i + 1) : 0.0;
    t -= wheels[i].phi * load_N[i];
  }
  tension_N[n] = t;
  tension_N[n + 1] = t - in.idler_jump_N;
  return true;
}

}  // namespace trackride
