#include "trackride/geometry.hpp"

#include <numbers>

namespace trackride {
namespace {

constexpr double kHalfPi = 0.5 * std::numbers::pi;
constexpr double kThetaLow = -kHalfPi + 1e-9;  // wheel straight above the pivot
constexpr double kThetaHigh = kHalfPi - 1e-9;  // wheel straight below it

// Height of the wheel centre above the trajectory for arm angle theta.
struct Gap {
  double value, derivative, second_derivative;
  ArmOnTrajectory arm;
};

// W = B - l (sense cos theta, sin theta): sense +1 trailing, -1 leading.
Gap gap(const Trajectory& trajectory, const Vec2& p_B, double l, double sense, double theta,
        double c, double s) {
  Gap g;
  g.arm.theta_rad = theta;
  g.arm.cos_theta = c;
  g.arm.sin_theta = s;
  g.arm.centre = trajectory.at(p_B.x() - sense * l * c);
  g.arm.reach = c + sense * g.arm.centre.slope * s;
  g.value = p_B.y() - l * s - g.arm.centre.y_m;
  g.derivative = -l * g.arm.reach;
  // d/dtheta of -l (c + sense f'(x) s), with dx/dtheta = sense l s.
  g.second_derivative =
      l * s - l * l * g.arm.centre.curvature_per_m * s * s - sense * l * g.arm.centre.slope * c;
  return g;
}

Gap gap(const Trajectory& trajectory, const Vec2& p_B, double l, double sense, double theta) {
  return gap(trajectory, p_B, l, sense, theta, std::cos(theta), std::sin(theta));
}

enum class Newton { kGoing, kConverged, kFailed };

// One iteration of Newton on eq 18 with Halley's correction (the gap's second
// derivative from the trajectory's curvature): about 2.1 iterations from the
// warm start instead of 2.7 on Fig 4. `arm` holds the iterate's angle, cosine
// and sine, and on convergence the solution. Small steps turn (cos, sin) by a
// Taylor rotation (truncation below 1e-20 for |step| < 1e-2) instead of
// calling sincos.
Newton newton_iteration(const Trajectory& trajectory, const Vec2& p_B, double l, double sense,
                        ArmOnTrajectory& arm) {
  double theta = arm.theta_rad, c = arm.cos_theta, s = arm.sin_theta;
  const Gap g = gap(trajectory, p_B, l, sense, theta, c, s);
  if (!(g.arm.reach > 1e-9)) return Newton::kFailed;
  // Halley's step 2 g g' / (2 g'^2 - g g'') (cubic convergence) while it is
  // within a factor 2 of Newton's g / g', Newton's otherwise; one division
  // either way, as the iteration is a chain of dependent latencies.
  const double d2 = g.derivative * g.derivative;
  const double halley = 2.0 * d2 - g.value * g.second_derivative;
  const bool corrected = halley > d2 && halley < 4.0 * d2;
  const double step = corrected ? 2.0 * g.value * g.derivative / halley : g.value / g.derivative;
  theta -= step;
  if (theta < kThetaLow || theta > kThetaHigh) return Newton::kFailed;
  if (std::abs(step) < 1e-2) {
    const double q = step * step;
    const double cd = 1.0 - q * (0.5 - q * (1.0 / 24.0 - q / 720.0));
    const double sd = step * (1.0 - q * (1.0 / 6.0 - q * (1.0 / 120.0 - q / 5040.0)));
    const double c_new = c * cd + s * sd;  // rotate by -step
    s = s * cd - c * sd;
    c = c_new;
  } else {
    c = std::cos(theta);
    s = std::sin(theta);
  }
  // Cubic convergence: after a Halley step below 1e-8 rad the error is
  // ~1e-24 (a Newton step's ~1e-16), so the right-hand side carries no
  // solver noise (BDF at rtol 1e-10 needs it). The trajectory at the new
  // centre is this iterate's lookup carried dx (about l 1e-8 m) along its
  // cubic by Taylor's series, exact within the node interval, instead of a
  // second lookup on the evaluation's critical path (MODEL.md s5).
  arm.theta_rad = theta;
  arm.cos_theta = c;
  arm.sin_theta = s;
  if (!(std::abs(step) < 1e-8)) return Newton::kGoing;
  const double dx = sense * l * (g.arm.cos_theta - c);  // x_new - x_old, x = B_x - sense l cos
  TrajectorySample& f = arm.centre = g.arm.centre;
  if (f.beside_corner) {  // the polynomial may end at a corner within dx: look up again
    f = trajectory.at(p_B.x() - sense * l * c);
  } else if (trajectory.fit() == TrajectoryFit::kQuintic) {  // its polynomial to the fifth power, exactly
    const double f4 = f.fourth_per_m3, f5 = f.fifth_per_m4;
    f.y_m += dx * (f.slope + dx * (0.5 * f.curvature_per_m +
                                   dx * (f.third_per_m2 / 6.0 + dx * (f4 / 24.0 + dx * (f5 / 120.0)))));
    f.slope += dx * (f.curvature_per_m + dx * (0.5 * f.third_per_m2 + dx * (f4 / 6.0 + dx * (f5 / 24.0))));
    f.curvature_per_m += dx * (f.third_per_m2 + dx * (0.5 * f4 + dx * (f5 / 6.0)));
    f.third_per_m2 += dx * (f4 + dx * (0.5 * f5));
    f.fourth_per_m3 += dx * f5;
  } else {
    f.y_m += dx * (f.slope + dx * (0.5 * f.curvature_per_m + dx * (f.third_per_m2 / 6.0)));
    f.slope += dx * (f.curvature_per_m + dx * (0.5 * f.third_per_m2));
    f.curvature_per_m += dx * f.third_per_m2;
  }
  arm.reach = c + sense * f.slope * s;
  return arm.reach > 1e-9 ? Newton::kConverged : Newton::kFailed;
}

constexpr int kNewtonIterations = 30;

bool newton(const Trajectory& trajectory, const Vec2& p_B, double l, double sense,
            const ArmOnTrajectory& start, ArmOnTrajectory& out) {
  out = start;
  for (int it = 0; it < kNewtonIterations; ++it) {
    const Newton status = newton_iteration(trajectory, p_B, l, sense, out);
    if (status != Newton::kGoing) return status == Newton::kConverged;
  }
  return false;
}

// The robust path: the first descent through the curve as the arm swings
// down from above the pivot, bracketed and bisected, then polished by Newton.
bool scan_arm(const Trajectory& trajectory, const Vec2& p_B, double arm_length_m, double sense,
              ArmOnTrajectory& out) {
  constexpr int kScan = 256;
  double lo = kThetaLow;
  double g_lo = gap(trajectory, p_B, arm_length_m, sense, lo).value;
  for (int k = 1; k <= kScan; ++k) {
    const double hi = kThetaLow + (kThetaHigh - kThetaLow) * k / kScan;
    const double g_hi = gap(trajectory, p_B, arm_length_m, sense, hi).value;
    if (g_lo > 0.0 && g_hi <= 0.0) {
      double a = lo, b = hi;
      for (int it = 0; it < 60 && b - a > 1e-14; ++it) {
        const double mid = 0.5 * (a + b);
        (gap(trajectory, p_B, arm_length_m, sense, mid).value > 0.0 ? a : b) = mid;
      }
      if (newton(trajectory, p_B, arm_length_m, sense, ArmOnTrajectory::at_angle(0.5 * (a + b)), out))
        return true;
      out = gap(trajectory, p_B, arm_length_m, sense, 0.5 * (a + b)).arm;
      return out.reach > 1e-9;
    }
    lo = hi;
    g_lo = g_hi;
  }
  return false;
}

}  // namespace

bool solve_arm_on_trajectory(const Trajectory& trajectory, const Vec2& p_B, double arm_length_m,
                             double sense, const ArmOnTrajectory& guess, ArmOnTrajectory& out) {
  return newton(trajectory, p_B, arm_length_m, sense, guess, out) ||
         scan_arm(trajectory, p_B, arm_length_m, sense, out);
}

int solve_arms_on_trajectory(const Trajectory& trajectory, double arm_length_m, std::span<ArmSolve> arms) {
  for (ArmSolve& a : arms) {
    a.arm = a.guess;
    a.solved = a.newton_failed = false;
  }
  // Lockstep: iteration k of every wheel before iteration k + 1 of any, so
  // that the wheels' independent chains overlap in the processor.
  std::size_t going = arms.size();
  for (int it = 0; it < kNewtonIterations && going > 0; ++it) {
    going = 0;
    for (ArmSolve& a : arms) {
      if (a.solved || a.newton_failed) continue;
      const Newton status = newton_iteration(trajectory, a.p_B, arm_length_m, a.sense, a.arm);
      a.solved = status == Newton::kConverged;
      a.newton_failed = status == Newton::kFailed;
      going += status == Newton::kGoing;
    }
  }
  for (std::size_t k = 0; k < arms.size(); ++k) {
    ArmSolve& a = arms[k];
    if (!a.solved && !scan_arm(trajectory, a.p_B, arm_length_m, a.sense, a.arm)) return static_cast<int>(k);
    a.solved = true;
  }
  return -1;
}

double arm_rate_on_trajectory(const ArmOnTrajectory& arm, const Vec2& v_B, double arm_length_m) {
  // W = B - l u(theta), u = (sense c, s): dW/dt = v_B - l theta_dot u'(theta);
  // (-f', 1) . dW/dt = 0, and reach = c + sense f' s carries the sense.
  return (v_B.y() - arm.centre.slope * v_B.x()) / (arm_length_m * arm.reach);
}

Vec2 arm_rate_gain(const ArmOnTrajectory& arm, double arm_length_m) {
  return Vec2{-arm.centre.slope, 1.0} / (arm_length_m * arm.reach);
}

double arm_acceleration_on_trajectory(const ArmOnTrajectory& arm, const Vec2& a_B,
                                      double theta_dot, double v_W_x, double arm_length_m,
                                      double sense) {
  // d2/dt2 [W_y - f(W_x)] = 0 with d2W/dt2 = a_B - l (theta_dd u' - theta_dot^2 u).
  const double c = arm.cos_theta, s = arm.sin_theta;
  const double fp = arm.centre.slope;
  const double rhs = (a_B.y() - fp * a_B.x()) + arm_length_m * theta_dot * theta_dot * (s - sense * fp * c) -
                     arm.centre.curvature_per_m * v_W_x * v_W_x;
  return rhs / (arm_length_m * arm.reach);
}

}  // namespace trackride
