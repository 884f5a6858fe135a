// Geometry stage: frames and the trailing-arm kinematics of eq 18.
// Ground frame: x forward, y up. Chassis frame C: origin at the chassis centre
// of mass, rotated by the pitch psi (nose up positive, counter-clockwise).
// Arm of wheel i: W_i = B_i - l_e u(theta_i), u(theta) = (cos theta, sin theta),
// theta_i = alpha_i + psi the arm angle in the ground frame (eq 18); alpha_i is
// measured in the chassis frame, positive when the wheel swings down.
#pragma once

#include <cmath>
#include <span>

#include "trackride/trajectory.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

/// k-component of the planar cross product a x b.
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }
/// k x v: v turned a quarter turn counter-clockwise.
inline Vec2 perp(const Vec2& v) { return {-v.y(), v.x()}; }
inline Vec2 unit(double angle_rad) { return {std::cos(angle_rad), std::sin(angle_rad)}; }
/// A planar rotation R(angle), its sine and cosine computed once.
struct Rotation {
  explicit Rotation(double angle_rad) : c(std::cos(angle_rad)), s(std::sin(angle_rad)) {}
  // As c v +- s perp(v): the same bits as the componentwise products, in
  // packed arithmetic (GCC stores two computed scalars and reloads them as a
  // pair, a store-forwarding stall on the evaluation's critical path).
  Vec2 operator*(const Vec2& v) const { return c * v + s * perp(v); }
  /// R^T v: a ground-frame vector expressed in the rotated frame.
  Vec2 inverse(const Vec2& v) const { return c * v - s * perp(v); }
  double c, s;
};

/// A wheel whose centre rides on the trajectory, solved from eq 18.
struct ArmOnTrajectory {
  double theta_rad = 0;        ///< ground-frame arm angle
  double cos_theta = 1, sin_theta = 0;
  /// An arm at `theta_rad` (a warm start), its centre not yet evaluated.
  static ArmOnTrajectory at_angle(double theta_rad) {
    ArmOnTrajectory a;
    a.theta_rad = theta_rad;
    a.cos_theta = std::cos(theta_rad);
    a.sin_theta = std::sin(theta_rad);
    return a;
  }
  double reach = 0;            ///< cos(theta) + sense f' sin(theta) > 0: the arm swings into the curve
  TrajectorySample centre;     ///< trajectory at the wheel centre's x
};

/// Solves eq 18 for the arm angle theta (rad, ground frame) that puts the
/// centre of a wheel on an arm of `arm_length_m` about the pivot `p_B` (ground
/// frame, m) on the trajectory, on the branch that the wheel reaches when it
/// swings down from above. The wheel centre is W = B - l (sense cos theta,
/// sin theta): `sense` +1 for a trailing arm (wheel behind the pivot), -1 for
/// a leading one; theta > 0 is below the pivot either way. `guess` is the warm
/// start (angle with its cosine and sine, e.g. the previous solution). Returns
/// false when no such angle exists in (-pi/2, pi/2): the wheel cannot reach.
bool solve_arm_on_trajectory(const Trajectory& trajectory, const Vec2& p_B, double arm_length_m,
                             double sense, const ArmOnTrajectory& guess, ArmOnTrajectory& out);

/// One wheel's eq 18 for solve_arms_on_trajectory: its pivot (ground frame,
/// m), its arm's sense and warm start in; its solution out.
struct ArmSolve {
  Vec2 p_B;
  double sense = 1.0;
  ArmOnTrajectory guess;
  ArmOnTrajectory arm;        ///< the solution, where `solved`
  bool solved = false;
  bool newton_failed = false;  ///< (the robust scan was needed)
};

/// solve_arm_on_trajectory for several wheels on arms of one length, with
/// the same results bit for bit: their Newton iterations run in lockstep, so
/// that the wheels' independent chains of dependent operations overlap.
/// Returns -1, or the first k whose wheel cannot reach (the wheels after it
/// are then unspecified).
int solve_arms_on_trajectory(const Trajectory& trajectory, double arm_length_m, std::span<ArmSolve> arms);

/// d theta / dt of a wheel held on the trajectory, from differentiating eq 18
/// once: n . dW/dt = 0 with n ~ (-f', 1). v_B: pivot velocity, m/s.
double arm_rate_on_trajectory(const ArmOnTrajectory& arm, const Vec2& v_B, double arm_length_m);

/// How a wheel held on the trajectory turns with its pivot's motion:
/// (-f', 1) / (l reach), the rad/s of theta per m/s of pivot velocity, and
/// equally the rad/s^2 of theta'' per m/s^2 of pivot acceleration (eq 18
/// differentiated once and twice).
Vec2 arm_rate_gain(const ArmOnTrajectory& arm, double arm_length_m);

/// d^2 theta / dt^2 of a wheel held on the trajectory (eq 18 differentiated
/// twice). a_B: pivot acceleration (m/s^2), theta_dot: arm rate (rad/s),
/// v_W_x: horizontal velocity of the wheel centre (m/s).
double arm_acceleration_on_trajectory(const ArmOnTrajectory& arm, const Vec2& a_B,
                                      double theta_dot, double v_W_x, double arm_length_m,
                                      double sense);

}  // namespace trackride
