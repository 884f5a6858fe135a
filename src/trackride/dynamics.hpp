// Dynamics stage: the reduced model's right-hand side (paper eqs 1, 2, 5-14,
// 18-20) and the switching functions of the contact modes.
//
// State y (SI): [x_c, y_c, psi, vx_c, vy_c, psi_dot, alpha_1, alpha_dot_1, ...,
// alpha_N, alpha_dot_N]. Chassis centre of mass C in the ground frame, pitch
// psi nose-up positive. A wheel's (alpha, alpha_dot) entries are integrated
// only while it is airborne; on the road they follow from eq 18 and are
// frozen in y (zero derivative) until the wheel lifts off.
#pragma once

#include <array>
#include <limits>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "trackride/band.hpp"
#include "trackride/contact.hpp"
#include "trackride/geometry.hpp"
#include "trackride/ground.hpp"
#include "trackride/tension.hpp"
#include "trackride/trajectory.hpp"
#include "trackride/vehicle.hpp"

namespace trackride {

constexpr int kChassisStates = 6;
/// Root functions per wheel (see Model::roots).
constexpr int kRootsPerWheel = 3;
/// A wheel on the road lifts off once min(reach, cos theta) falls to this: the
/// arm is nearly tangent to the curve (the kinematic solution is about to
/// vanish and its rate grows as 1/reach) or nearly vertical.
constexpr double kReachMargin = 0.05;
/// The hull's belly is sampled at least this often along its length, m
/// (docs/MODEL.md s8d): a tenth of a 0.3 m road wheel.
constexpr double kHullSpacing_m = 0.03;
/// The steepest trajectory a wheel stays on or lands on (dy/dx): beyond it the
/// centre is on a wall or a cliff's face, which the reduced model has no
/// contact for (run.cpp refuses rising walls; on a drop the wheel flies).
constexpr double kSteepestContact = 50.0;
/// The least fraction of its frictionless value that eq 19's load lever may
/// keep, and the least factor by which a wheel passes on the band's tension
/// (docs/MODEL.md s7c): where the band friction under a wheel would take
/// either below it, the friction is held there.
constexpr double kFrictionHold = 0.1;

enum class WheelMode : std::uint8_t {
  kContact,   ///< centre on the trajectory, load from eq 19 (>= 0)
  kAirborne,  ///< free arm, eq 20
  kHeld,      ///< centre on the trajectory at zero load: eq 19 would need a pull from the
              ///< road, yet the free arm would move into it (the wheel inertia the reduced
              ///< model drops carries the difference)
  kPenalty,   ///< traditional model: arm integrated (eq 5), road force from the wheel
              ///< circle's penetration into the road itself (eq 8); never switches
};

inline const char* mode_name(WheelMode mode) {
  switch (mode) {
    case WheelMode::kContact: return "contact";
    case WheelMode::kAirborne: return "airborne";
    case WheelMode::kHeld: return "held";
    case WheelMode::kPenalty: return "penalty";
  }
  return "?";
}

/// Chassis accelerations (a_x, a_y in m/s^2, psi'' in rad/s^2), ground frame.
using ChassisAcc = Eigen::Vector3d;

/// Everything the pipeline computes for one wheel at one instant.
struct WheelState {
  double alpha_rad = 0, alpha_rate_radps = 0;  ///< arm angle in the chassis frame and its rate
  double theta_rad = 0, theta_rate_radps = 0;  ///< the same in the ground frame
  ArmOnTrajectory arm;                         ///< eq 18 solution (contact and held wheels)
  Vec2 p_B{0, 0}, v_B{0, 0};                   ///< pivot, ground frame
  Vec2 p_W{0, 0}, v_W{0, 0};                   ///< wheel centre, ground frame
  Vec2 normal{0, 1}, tangent{1, 0};            ///< road normal and t = n x k at the contact
  Vec2 p_G{0, 0};                              ///< contact point G = W - R_w n
  double slip_speed_mps = 0;                   ///< v_a of eq 10
  double load_N = 0;                           ///< F_N (eq 19), 0 when not loaded
  double contact_load_N = 0;                   ///< F_N eq 19 gives if this wheel alone is put in
                                               ///< contact (= load_N for contact wheels)
  double friction_N = 0;                       ///< F_f along t (eq 9 regularised)
  double moment_known_Nm = 0;                  ///< M_tb + M_G
  double moment_tension_Nm = 0;                ///< M_tk (eq 14)
  double gap_m = 0;                            ///< height of the centre above the trajectory
  double free_theta_acc = 0;                   ///< theta'' the arm would have if free (eq 5, F_N = 0)
  double held_theta_acc = 0;                   ///< theta'' that keeps the centre on the curve
                                               ///< (contact and held wheels; 0 otherwise)
  double alpha_acc = 0;                        ///< alpha'' (airborne and penalty wheels)
  Vec2 road_force{0, 0};                       ///< normal plus friction from the road, N, ground frame
  double road_moment_B_Nm = 0;                 ///< its moment about the pivot B (eq 11)
  WheelContacts contacts;                      ///< penalty wheels: where the circle overlaps the road
  double penetration_m = 0;                    ///< penalty wheels: deepest delta (eq 8), 0 if clear

  /// > 0: a free arm would rise off the curve (its centre accelerates away).
  double separation() const { return held_theta_acc - free_theta_acc; }
  /// > 0 while the trajectory under the centre is no steeper than
  /// kSteepestContact (from the normal: |dy/dx| = |n_x / n_y|), as a fraction.
  double wall_margin() const { return 1.0 - std::abs(normal.x()) / (kSteepestContact * normal.y()); }
};

/// The corners of the trajectory around a wheel on the road (docs/MODEL.md
/// s11b): discrete state the driver sets at every settle, from the centre's
/// abscissa there, and keeps as the trajectory's window moves. The wheel's
/// corner root fires where its centre reaches either.
struct CornerBracket {
  double from_m = std::numeric_limits<double>::quiet_NaN();  ///< the centre's x at the settle (NaN: none)
  double behind_m = -std::numeric_limits<double>::infinity();  ///< the last corner at or before it
  double ahead_m = std::numeric_limits<double>::infinity();    ///< the first after it
};

/// Workspace and results of one evaluation; preallocated, reused every call.
struct Evaluation {
  std::vector<WheelState> wheels;
  std::vector<ArmOnTrajectory> arm_guess;  ///< warm starts for eq 18, carried between calls
  std::vector<ArmSolve> arm_solves;        ///< eq 18 of the wheels on the road, in wheel order
  std::vector<Circle> circles;
  BandPath band;
  std::vector<WheelLoadTerms> terms;
  TensionWorkspace tension_ws;
  std::vector<double> tension_N;  ///< span tensions T_1 .. T_{N+2}, >= 0
  BandSlack slack;                ///< the slack span, if any, and the length it holds
  std::vector<double> load_N;
  std::vector<double> contact_load_N;  ///< scratch: loads with one held wheel put back in contact
  std::vector<double> trial_tension_N;  ///< scratch: the tensions of that trial
  /// Wheel inertia on the road (Model::set_wheel_inertia_on_road): per wheel on
  /// the road, M_tb + M_G without the inertia term, and theta''_c = offset +
  /// gain . (a_x, a_y, psi'') (eq 18 twice differentiated).
  std::vector<double> free_m_known;
  std::vector<double> theta_acc_offset;
  std::vector<ChassisAcc> theta_acc_gain;
  std::vector<double> response_moment_Nm;            ///< scratch of the inertia solve
  std::array<std::vector<double>, 3> load_response_N;  ///< dN/dq, one column per q_j
  /// The band's lower spans on the ground (Model::set_track_on_ground): span
  /// k runs from circle k to circle k + 1, k = 0 .. N (ground frame).
  std::vector<SpanOnGround> ground;
  std::vector<SpanGroundLoad> ground_load;   ///< what the ground does to each, per newton
  std::vector<double> ground_slip_mps;       ///< the band's slip at each span's contact (eq 10)
  std::vector<double> weighted_segment_m;    ///< eq 13's weights of the spans (N + 2)
  std::array<std::vector<double>, 5> ground_chain;  ///< scratch of the inertia solve's span tensions
  bool on_ground = false;                    ///< some span rests on the ground now
  Vec2 ground_force{0, 0};                   ///< the ground's force on the band, all spans, N
  /// The road's force on the hull's belly (s8d), N, its moment about C, N m,
  /// the power its damping and friction take, W, and the deepest penetration, m.
  Vec2 hull_force{0, 0};
  double hull_moment_Nm = 0, hull_dissipated_W = 0, hull_penetration_m = 0;
  /// Per wheel: the corners around it while it is on the road, set by the
  /// driver (Model::bracket_corners), read by Model::roots; evaluate() leaves
  /// them alone.
  std::vector<CornerBracket> corners;
  int unreachable_wheel = -1;      ///< after a failed evaluate: the wheel whose arm missed
  int friction_held = 0;           ///< wheels whose friction is held (kFrictionHold)
  Vec2 chassis_acc{0, 0};          ///< m/s^2, ground frame
  double pitch_acc = 0;            ///< rad/s^2
  double sprocket_torque_Nm = 0;   ///< (T_1 - T_{N+2}) R_spr
  /// Power terms for the energy balance, W.
  double sprocket_power_W = 0, dissipated_W = 0;
};

/// The chassis motion every stage reads, from the state vector.
struct ChassisMotion {
  Vec2 r_c, v_c;           ///< centre of mass position and velocity, ground frame, m and m/s
  double psi, psi_dot;     ///< pitch (rad, nose up) and its rate (rad/s)
  Rotation rotation;       ///< R(psi): chassis frame to ground frame
  double band_speed_mps;   ///< R_spr omega, the band's speed along the chassis
  /// Eq 10: slip of the band at a contact point p_G (ground frame), the
  /// chassis-carried velocity there along the unit tangent minus the band's
  /// speed along the chassis, m/s.
  double slip_speed(const Vec2& p_G, const Vec2& tangent) const {
    return (v_c + psi_dot * perp(p_G - r_c)).dot(tangent) - band_speed_mps;
  }
};

/// How the chassis responds to a force `force_N` at `at_m` (ground frame):
/// (F / m, (at - C) x F / J), eqs 1-2 per unit of that force (or impulse).
inline ChassisAcc chassis_response(const VehicleParams& p, const Vec2& r_c, const Vec2& at_m,
                                   const Vec2& force_N) {
  return ChassisAcc{force_N.x() / p.total_mass_kg(), force_N.y() / p.total_mass_kg(),
                    cross(at_m - r_c, force_N) / p.chassis_pitch_inertia_kgm2};
}

/// How a wheel held on the trajectory turns with the chassis: theta' = e .
/// (vx, vy, psi') and theta''_c = e . (ax, ay, psi'') + the rest, with e =
/// (g, g . (k x r_CB)) and g = arm_rate_gain (eq 18 differentiated, s5).
inline ChassisAcc arm_chassis_gain(const WheelState& w, const Vec2& r_c, double arm_length_m) {
  const Vec2 g = arm_rate_gain(w.arm, arm_length_m);
  return ChassisAcc{g.x(), g.y(), g.dot(perp(w.p_B - r_c))};
}

/// tanh for eq 9's regularised friction, from one exp: (1 - e) / (1 + e) with
/// e = exp(-2|x|), the sign of x restored. Within 3e-16 of std::tanh (absolute,
/// which is what a force needs), odd, exactly +-1 beyond |x| of about 19; 3 %
/// of an evaluation cheaper than glibc's tanh, which goes through expm1.
double friction_tanh(double x);

/// A compliant wheel-road contact: penalty force F_N = k delta + c delta_dot
/// along the normal while delta > 0, never pulling (eq 8, sign as derived in
/// docs/MODEL.md). The traditional model measures delta against `road`
/// itself (find_road_contacts); the reduced model with compliant wheels
/// (`road` null, docs/MODEL.md s8c) against its trajectory (trajectory_contact).
struct PenaltyContact {
  std::shared_ptr<const Road> road;
  double stiffness_N_per_m = 0;  ///< k, > 0
  double damping_Ns_per_m = 0;   ///< c, >= 0
  bool on_trajectory = false;    ///< delta from the trajectory (road null)
};

class Model {
 public:
  /// `sprocket_speed_radps` >= 0 turns the band at R_spr omega relative to
  /// the chassis; S_0 in m (see unstretched_band_length_m).
  Model(VehicleParams vehicle, std::shared_ptr<const Trajectory> trajectory,
        double sprocket_speed_radps, double unstretched_band_length_m);

  const VehicleParams& vehicle() const { return vehicle_; }
  const Trajectory& trajectory() const { return *trajectory_; }
  const std::shared_ptr<const Trajectory>& trajectory_ptr() const { return trajectory_; }
  int wheel_count() const { return vehicle_.wheel_count(); }
  int state_size() const { return kChassisStates + 2 * wheel_count(); }
  /// The contact roots (Model::roots, kRootsPerWheel per wheel): none with
  /// penalty wheels, which do not switch.
  int contact_root_count() const { return penalty_wheels() ? 0 : kRootsPerWheel * wheel_count(); }
  /// Two roots per arm stop, after the contact roots: alpha - alpha_stop and
  /// its negative, so that a step ends where an arm meets or leaves a stop
  /// (its moment's corner) in either direction (docs/MODEL.md s18a).
  int stop_root_count() const { return 2 * static_cast<int>(stops_.size()); }
  double sprocket_speed_radps() const { return sprocket_speed_radps_; }
  double unstretched_band_length_m() const { return tension_inputs_.unstretched_length_m; }

  /// A free wheel lands once its centre is this far (m) below the trajectory.
  /// The hysteresis keeps integration error in alpha from re-landing a wheel
  /// that grazes the curve; set it a few times the error the tolerances allow.
  void set_landing_depth(double depth_m) { landing_depth_m_ = depth_m; }
  double landing_depth_m() const { return landing_depth_m_; }

  /// Makes every wheel a kPenalty wheel: the traditional model, pushing
  /// against `contact.road` (the trajectory then only serves the start-up),
  /// or the reduced model with compliant wheels (contact.on_trajectory).
  void use_penalty_contact(PenaltyContact contact) { penalty_ = std::move(contact); }
  bool full() const { return penalty_.road != nullptr; }
  /// The wheels are penalty wheels (integrated arms, no switching).
  bool penalty_wheels() const { return full() || penalty_.on_trajectory; }
  const PenaltyContact& penalty_contact() const { return penalty_; }
  /// Root functions the integrator must watch: the contact roots, then the stops'.
  int active_root_count() const { return contact_root_count() + stop_root_count(); }

  /// Keeps the inertia J_w of the arms and wheels on the road (the paper
  /// drops it, eq 19): a wheel on the road turns with theta''_c, so its load
  /// carries J_w theta''_c and the chassis feels it through the road force
  /// (docs/MODEL.md s7b). Off by default, as in the paper.
  void set_wheel_inertia_on_road(bool on) { inertia_on_road_ = on; }
  bool wheel_inertia_on_road() const { return inertia_on_road_; }

  /// Lets the band's lower run rest on `road` between and beyond the road
  /// wheels as a taut string (ground.hpp, docs/MODEL.md s8b), in either
  /// model; null: the paper's straight band.
  void set_track_on_ground(std::shared_ptr<const Road> road) { ground_road_ = std::move(road); }
  /// The hull's belly meets `road` (the vehicle's hull, docs/MODEL.md s8d).
  void set_hull_road(std::shared_ptr<const Road> road) { hull_road_ = std::move(road); }
  bool track_on_ground() const { return ground_road_ != nullptr; }

  /// Replaces eq 13 by T_1 = value (calibration of S_0 at a given pretension).
  void prescribe_rear_tension(std::optional<double> tension_N) { prescribed_tension_N_ = tension_N; }

  Evaluation make_evaluation() const;
  /// Runs the pipeline at state y (size state_size()) for the given modes.
  /// Returns false when a contact or held wheel cannot reach the trajectory or
  /// the band has no path; `ev` is then incomplete.
  bool evaluate(const double* y, const std::vector<WheelMode>& modes, Evaluation& ev) const;
  /// dy/dt from a successful evaluate().
  void derivatives(const double* y, const std::vector<WheelMode>& modes, const Evaluation& ev,
                   double* ydot) const;
  /// Switching functions; a mode changes where one crosses from + to -
  /// (penalty wheels: all 1, they never switch):
  /// contact: [F_N, reach margin, corner distance]; held: [-contact F_N,
  /// reach margin, -separation]; airborne: [gap + landing depth, cos theta -
  /// kReachMargin, 1] (the second stops the run); reach margin =
  /// min(min(reach, cos theta) - kReachMargin, wall margin); corner distance
  /// = min(1, x_W - behind, ahead - x_W), m, from ev.corners (a corner is an
  /// impact, not a switch: docs/MODEL.md s11b).
  void roots(const std::vector<WheelMode>& modes, const Evaluation& ev, double* g) const;
  /// Sets ev.corners of every wheel in contact from its centre in `ev` (a
  /// settled evaluation), and clears the others'.
  void bracket_corners(const std::vector<WheelMode>& modes, Evaluation& ev) const;
  /// Brackets again from each wheel's centre at its settle, with the corners
  /// the trajectory's window holds now (it has moved on since).
  void rebracket_corners(Evaluation& ev) const;

 private:
  // The stages of evaluate(), in order (dynamics.cpp says what each reads and
  // writes). A stage returning false leaves `ev` incomplete.
  ChassisMotion chassis_motion(const double* y) const;
  bool arm_kinematics_stage(const double* y, const ChassisMotion& chassis,
                            const std::vector<WheelMode>& modes, Evaluation& ev) const;
  bool road_contact_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                          Evaluation& ev) const;
  void hull_stage(const ChassisMotion& chassis, Evaluation& ev) const;
  void track_ground_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                          Evaluation& ev) const;
  void band_terms(Evaluation& ev) const;
  void road_friction_stage(const std::vector<WheelMode>& modes, Evaluation& ev) const;
  void suspension_stage(Evaluation& ev) const;
  bool band_stage(Evaluation& ev) const;
  ChassisAcc ground_gain(const SpanGroundLoad& load) const;
  bool tension_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                     Evaluation& ev) const;
  bool inertial_loads(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                      const TensionInputs& inputs, Evaluation& ev, bool& solved) const;
  ChassisAcc unloaded_chassis_acc(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                                  const Evaluation& ev) const;
  ChassisAcc load_gain(const ChassisMotion& chassis, const WheelState& w, const WheelLoadTerms& t) const;
  void force_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                   Evaluation& ev) const;
  void arm_acceleration_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                              Evaluation& ev) const;

  VehicleParams vehicle_;
  std::shared_ptr<const Trajectory> trajectory_;
  double sprocket_speed_radps_;
  TensionInputs tension_inputs_;
  std::optional<double> prescribed_tension_N_;
  struct ArmStop {
    int wheel;
    double angle_rad;
  };
  std::vector<ArmStop> stops_;  // every station's bump and rebound stops
  double landing_depth_m_ = 1e-6;
  bool inertia_on_road_ = false;
  PenaltyContact penalty_;
  std::shared_ptr<const Road> ground_road_;
  std::shared_ptr<const Road> hull_road_;
};

}  // namespace trackride
