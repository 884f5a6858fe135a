#include "trackride/dopri.hpp"

#include <cmath>

namespace trackride {
namespace {

// Dormand & Prince (1980), the RK5(4)7FM pair; dense output of order 4
// (Hairer, Norsett & Wanner, Solving ODEs I, II.6, and their DOPRI5 code).
// The system is autonomous, so the nodes c_i (1/5, 3/10, 4/5, 8/9, 1, 1) do
// not appear.
constexpr double a21 = 1.0 / 5;
constexpr double a31 = 3.0 / 40, a32 = 9.0 / 40;
constexpr double a41 = 44.0 / 45, a42 = -56.0 / 15, a43 = 32.0 / 9;
constexpr double a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729;
constexpr double a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176,
                 a65 = -5103.0 / 18656;
constexpr double a71 = 35.0 / 384, a73 = 500.0 / 1113, a74 = 125.0 / 192, a75 = -2187.0 / 6784,
                 a76 = 11.0 / 84;
// Error estimate: y5 - y4.
constexpr double e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200,
                 e6 = 22.0 / 525, e7 = -1.0 / 40;
constexpr double d1 = -12715105075.0 / 11282082432, d3 = 87487479700.0 / 32700410799,
                 d4 = -10690763975.0 / 1880347072, d5 = 701980252875.0 / 199316789632,
                 d6 = -1453857185.0 / 822651844, d7 = 69997945.0 / 29380423;

}  // namespace

Dopri5::Dopri5(int n, int n_roots, const Options& options, System& system)
    : RungeKuttaStepper(n, n_roots, options, system, 5) {
  for (auto* v : {&k2_, &k3_, &k4_, &k5_, &k6_, &ytmp_, &e_, &r1_, &r2_, &r3_, &r4_, &r5_}) v->assign(n, 0.0);
}

bool Dopri5::step(double h) {
  const double* y = y_.data();
  const double* k1 = f_.data();
  auto stage = [&](double* out, auto&& combine) {
    for (int k = 0; k < n_; ++k) ytmp_[k] = y[k] + h * combine(k);
    return eval(ytmp_.data(), out);
  };
  // A stage that cannot be evaluated (an arm off its curve): a shorter step.
  if (!stage(k2_.data(), [&](int k) { return a21 * k1[k]; })) return reject(h, 0.25);
  if (!stage(k3_.data(), [&](int k) { return a31 * k1[k] + a32 * k2_[k]; })) return reject(h, 0.25);
  if (!stage(k4_.data(), [&](int k) { return a41 * k1[k] + a42 * k2_[k] + a43 * k3_[k]; })) return reject(h, 0.25);
  if (!stage(k5_.data(), [&](int k) { return a51 * k1[k] + a52 * k2_[k] + a53 * k3_[k] + a54 * k4_[k]; }))
    return reject(h, 0.25);
  if (!stage(k6_.data(), [&](int k) {
        return a61 * k1[k] + a62 * k2_[k] + a63 * k3_[k] + a64 * k4_[k] + a65 * k5_[k];
      }))
    return reject(h, 0.25);
  for (int k = 0; k < n_; ++k)
    ynew_[k] = y[k] + h * (a71 * k1[k] + a73 * k3_[k] + a74 * k4_[k] + a75 * k5_[k] + a76 * k6_[k]);
  double* k7 = fnew_.data();
  if (!eval(ynew_.data(), k7)) return reject(h, 0.25);
  if (n_roots_ > 0) sys_.roots(g_new_.data());  // FSAL: the system is evaluated at ynew now
  for (int k = 0; k < n_; ++k)
    e_[k] = h * (e1 * k1[k] + e3 * k3_[k] + e4 * k4_[k] + e5 * k5_[k] + e6 * k6_[k] + e7 * k7[k]);
  const double err = error_norm(e_.data());
  if (!(err <= 1.0)) return reject(h, rejection_factor(err));
  // Accepted: the stiffness estimate (ytmp_ still holds Y6), the continuous
  // extension of this step, then move on.
  double df = 0.0, dy = 0.0;
  for (int k = 0; k < n_; ++k) {
    df += (k7[k] - k6_[k]) * (k7[k] - k6_[k]);
    dy += (ynew_[k] - ytmp_[k]) * (ynew_[k] - ytmp_[k]);
  }
  stiffness_ = dy > 0.0 ? h * std::sqrt(df / dy) : 0.0;
  for (int k = 0; k < n_; ++k) {
    const double diff = ynew_[k] - y[k];
    const double bspl = h * k1[k] - diff;
    r1_[k] = y[k];
    r2_[k] = diff;
    r3_[k] = bspl;
    r4_[k] = diff - h * k7[k] - bspl;
    r5_[k] = h * (d1 * k1[k] + d3 * k3_[k] + d4 * k4_[k] + d5 * k5_[k] + d6 * k6_[k] + d7 * k7[k]);
  }
  return accept(h, err);
}

void Dopri5::interpolate(double theta, double* out) const {
  const double theta1 = 1.0 - theta;
  for (int k = 0; k < n_; ++k)
    out[k] = r1_[k] + theta * (r2_[k] + theta1 * (r3_[k] + theta * (r4_[k] + theta1 * r5_[k])));
}

}  // namespace trackride
