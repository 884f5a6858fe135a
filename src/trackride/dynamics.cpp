#include "trackride/dynamics.hpp"

#include <algorithm>
#include <cmath>
#include <tuple>

#include <Eigen/LU>
#include <array>

namespace trackride {

double friction_tanh(double x) {
  const double e = std::exp(-2.0 * std::abs(x));
  return std::copysign((1.0 - e) / (1.0 + e), x);
}

namespace {

// Eq 8 and eqs 9-11 for one penalty wheel whose centre state is set in w;
// false when its centre is below the road.
bool penalty_forces(const VehicleParams& p, const PenaltyContact& penalty, const Trajectory& trajectory,
                    const ChassisMotion& chassis, WheelState& w, WheelLoadTerms& terms) {
  if (penalty.on_trajectory)
    trajectory_contact(trajectory, w.p_W, p.wheel_radius_m, w.contacts);
  else if (!find_road_contacts(*penalty.road, w.p_W, p.wheel_radius_m, w.contacts))
    return false;
  w.gap_m = w.contacts.clearance_m;
  w.load_N = w.friction_N = w.road_moment_B_Nm = w.penetration_m = w.slip_speed_mps = 0.0;
  w.road_force = Vec2{0.0, 0.0};
  // Frame for the outputs: the deepest contact's, else the road's (or the
  // trajectory's) under W.
  const double slope_under = penalty.on_trajectory ? trajectory.at(w.p_W.x()).slope : penalty.road->at(w.p_W.x()).slope;
  w.normal = Vec2{-slope_under, 1.0}.normalized();
  for (int k = 0; k < w.contacts.count; ++k) {
    const RoadContact& c = w.contacts.contact[k];
    // Eq 8 with the sign from the force balance: the road pushes the wheel out
    // along n with k delta + c delta_dot, delta_dot = -n . v_W (the road is
    // fixed and |W - P| is stationary in P), and never pulls.
    const double rate = -c.normal.dot(w.v_W);
    const double normal_N =
        std::max(0.0, penalty.stiffness_N_per_m * c.penetration_m + penalty.damping_Ns_per_m * rate);
    const Vec2 tangent{c.normal.y(), -c.normal.x()};  // t = n x k
    const Vec2 p_G = w.p_W - p.wheel_radius_m * c.normal;
    const double slip = chassis.slip_speed(p_G, tangent);
    // Eq 9 regularised, as in the reduced model.
    const double friction_N =
        -p.road_friction_coefficient * normal_N * friction_tanh(slip / p.friction_slip_speed_mps);
    const Vec2 f = normal_N * c.normal + friction_N * tangent;
    w.road_force += f;
    w.road_moment_B_Nm += cross(p_G - w.p_B, f);  // eq 11
    w.load_N += normal_N;
    w.friction_N += friction_N;
    if (c.penetration_m > w.penetration_m) {
      w.penetration_m = c.penetration_m;
      w.normal = c.normal;
      w.slip_speed_mps = slip;
    }
  }
  w.tangent = Vec2{w.normal.y(), -w.normal.x()};
  w.p_G = w.p_W - p.wheel_radius_m * w.normal;
  terms.given_friction_N = w.friction_N;  // eq 3: the band loses it across this wheel
  return true;
}

}  // namespace


Model::Model(VehicleParams vehicle, std::shared_ptr<const Trajectory> trajectory,
             double sprocket_speed_radps, double unstretched_band_length_m)
    : vehicle_(std::move(vehicle)), trajectory_(std::move(trajectory)),
      sprocket_speed_radps_(sprocket_speed_radps) {
  tension_inputs_.axial_stiffness_N = vehicle_.track_axial_stiffness_N;
  tension_inputs_.unstretched_length_m = unstretched_band_length_m;
  // Eq 12 corrected: the idler's friction moment resists the band, so the
  // span the band leaves the idler into is the tighter one: driving forward,
  // the lower front span (front idler) or the top span (rear idler); the
  // other way round when reversing. No loss at standstill.
  const double direction = (sprocket_speed_radps_ > 0.0) - (sprocket_speed_radps_ < 0.0);
  tension_inputs_.idler_jump_N =
      direction * vehicle_.idler_friction_moment_Nm / vehicle_.idler_radius_m;
  tension_inputs_.drive_at_front = vehicle_.sprocket_at_front;
  for (int i = 0; i < wheel_count(); ++i) {
    const StationSuspension& law = vehicle_.law(i);
    if (law.bump_stop_stiffness_Nm_per_rad > 0.0) stops_.push_back({i, law.bump_stop_angle_rad});
    if (law.rebound_stop_stiffness_Nm_per_rad > 0.0) stops_.push_back({i, law.rebound_stop_angle_rad});
  }
}

Evaluation Model::make_evaluation() const {
  const int n = wheel_count();
  Evaluation ev;
  ev.wheels.resize(n);
  ev.corners.assign(n, CornerBracket{});
  ev.arm_guess.resize(n);
  for (int i = 0; i < n; ++i) ev.arm_guess[i] = ArmOnTrajectory::at_angle(vehicle_.law(i).arm_free_angle_rad);
  ev.arm_solves.reserve(n);
  ev.circles.resize(n + 2);
  set_end_circles(vehicle_, ev.circles);  // rear circle (k = 0), front circle (k = N+1)
  ev.band.resize(n + 2);
  ev.terms.resize(n);
  ev.tension_ws.resize(n);
  ev.tension_N.assign(n + 2, 0.0);
  ev.trial_tension_N.assign(n + 2, 0.0);
  ev.load_N.assign(n, 0.0);
  ev.contact_load_N.assign(n, 0.0);
  ev.free_m_known.assign(n, 0.0);
  ev.theta_acc_offset.assign(n, 0.0);
  ev.theta_acc_gain.assign(n, ChassisAcc::Zero());
  ev.response_moment_Nm.assign(n, 0.0);
  for (auto& column : ev.load_response_N) column.assign(n, 0.0);
  ev.ground.resize(n + 1);
  ev.ground_load.resize(n + 1);
  ev.ground_slip_mps.assign(n + 1, 0.0);
  ev.weighted_segment_m.assign(n + 2, 0.0);
  for (auto& chain : ev.ground_chain) chain.assign(n + 1, 0.0);
  return ev;
}

// The pipeline of one evaluation, stage by stage (each stage's comment says
// what it reads => what it writes; each clears its outputs first).
bool Model::evaluate(const double* y, const std::vector<WheelMode>& modes, Evaluation& ev) const {
  const ChassisMotion chassis = chassis_motion(y);
  ev.unreachable_wheel = -1;
  if (!arm_kinematics_stage(y, chassis, modes, ev)) return false;
  if (!band_stage(ev)) return false;
  if (!road_contact_stage(chassis, modes, ev)) return false;
  track_ground_stage(chassis, modes, ev);
  hull_stage(chassis, ev);
  band_terms(ev);
  road_friction_stage(modes, ev);
  suspension_stage(ev);
  if (!tension_stage(chassis, modes, ev)) return false;
  force_stage(chassis, modes, ev);
  arm_acceleration_stage(chassis, modes, ev);
  return true;
}

ChassisMotion Model::chassis_motion(const double* y) const {
  return ChassisMotion{Vec2{y[0], y[1]}, Vec2{y[3], y[4]}, y[2], y[5], Rotation(y[2]),
                       vehicle_.sprocket_radius_m * sprocket_speed_radps_};
}

// y, modes => wheels[i].{alpha, theta and their rates, arm, p_B, v_B, p_W,
// v_W}, circles[i + 1], arm_guess. Eq 18 places a wheel on the road; a free
// (airborne or penalty) arm is read from y. False: a wheel cannot reach.
bool Model::arm_kinematics_stage(const double* y, const ChassisMotion& chassis,
                                 const std::vector<WheelMode>& modes, Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  const double l = p.arm_length_m;
  auto integrated = [&](int i) { return modes[i] == WheelMode::kAirborne || modes[i] == WheelMode::kPenalty; };
  ev.arm_solves.clear();
  for (int i = 0; i < wheel_count(); ++i) {
    WheelState& w = ev.wheels[i];
    const Vec2 r_B = chassis.rotation * p.p_CB_C[i];
    w.p_B = chassis.r_c + r_B;
    w.v_B = chassis.v_c + chassis.psi_dot * perp(r_B);
    if (!integrated(i)) ev.arm_solves.push_back({w.p_B, p.sense(i), ev.arm_guess[i], {}, false, false});
  }
  // Every wheel on the road at once (eq 18), in lockstep.
  const int failed = solve_arms_on_trajectory(*trajectory_, l, ev.arm_solves);
  std::size_t next = 0;  // the wheels on the road in order, as in arm_solves
  for (int i = 0; i < wheel_count(); ++i) {
    WheelState& w = ev.wheels[i];
    const double sense = p.sense(i);  // +1 trailing, -1 leading: theta = alpha + sense psi
    if (integrated(i)) {
      w.alpha_rad = y[kChassisStates + 2 * i];
      w.alpha_rate_radps = y[kChassisStates + 2 * i + 1];
      w.theta_rad = w.alpha_rad + sense * chassis.psi;
      w.theta_rate_radps = w.alpha_rate_radps + sense * chassis.psi_dot;
      w.arm = ArmOnTrajectory::at_angle(w.theta_rad);
    } else {
      if (static_cast<int>(next) == failed) {
        ev.unreachable_wheel = i;
        return false;
      }
      w.arm = ev.arm_solves[next++].arm;
      ev.arm_guess[i] = w.arm;
      w.theta_rad = w.arm.theta_rad;
      w.theta_rate_radps = arm_rate_on_trajectory(w.arm, w.v_B, l);
      w.alpha_rad = w.theta_rad - sense * chassis.psi;
      w.alpha_rate_radps = w.theta_rate_radps - sense * chassis.psi_dot;
    }
    const Vec2 u{sense * w.arm.cos_theta, w.arm.sin_theta};
    const Vec2 du{-sense * w.arm.sin_theta, w.arm.cos_theta};  // du / dtheta
    w.p_W = w.p_B - l * u;
    w.v_W = w.v_B - l * w.theta_rate_radps * du;
    ev.circles[i + 1] = {chassis.rotation.inverse(w.p_W - chassis.r_c), p.wheel_radius_m};
  }
  return true;
}

// Wheel kinematics => wheels[i].{gap, normal, tangent, p_G, slip}, terms[i].
// {loaded, a, phi, given_friction_N}; penalty wheels also their road force
// (eq 8) and its moment. Eq 10 slip, eq 9 regularised friction per newton,
// eq 11 moment per newton. False: a penalty wheel's centre is below the road.
bool Model::road_contact_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                               Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  for (int i = 0; i < wheel_count(); ++i) {
    WheelState& w = ev.wheels[i];
    WheelLoadTerms& t = ev.terms[i];
    t.loaded = modes[i] == WheelMode::kContact;
    t.given_friction_N = t.a = t.phi = 0.0;
    t.rho_in = 1.0;
    if (modes[i] == WheelMode::kPenalty) {
      if (!penalty_forces(p, penalty_, *trajectory_, chassis, w, t)) {
        ev.unreachable_wheel = i;
        return false;
      }
      continue;
    }
    w.penetration_m = 0.0;
    const TrajectorySample at_w =
        modes[i] == WheelMode::kAirborne ? trajectory_->at(w.p_W.x()) : w.arm.centre;
    w.gap_m = w.p_W.y() - at_w.y_m;
    // n = (-f', 1) / |(-f', 1)|, in scalars: a Vec2 built from two scalars and
    // normalised costs GCC a store-forwarding stall on the critical path.
    const double n_y = 1.0 / std::sqrt(1.0 + at_w.slope * at_w.slope);
    w.normal = Vec2{-at_w.slope * n_y, n_y};
    w.tangent = Vec2{n_y, at_w.slope * n_y};
    w.p_G = w.p_W - p.wheel_radius_m * w.normal;
    w.slip_speed_mps = chassis.slip_speed(w.p_G, w.tangent);
  }
  return true;
}

// Wheel slips, band terms => terms[i].{phi, a}, friction_held: the friction
// in a pass of its own over the wheels (each wheel's chain of latencies, a
// square root, a division, an exp, is then short enough for the processor
// to run the wheels' chains side by side), after the band's moments, which
// its hold needs.
void Model::road_friction_stage(const std::vector<WheelMode>& modes, Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  ev.friction_held = 0;
  for (int i = 0; i < wheel_count(); ++i) {
    // Penalty wheels have their friction from penalty_forces; airborne ones
    // carry no load, so no friction and no road moment.
    if (modes[i] == WheelMode::kPenalty || modes[i] == WheelMode::kAirborne) continue;
    const WheelState& w = ev.wheels[i];
    WheelLoadTerms& t = ev.terms[i];
    // Eq 9 regularised: F_f = -mu N tanh(v_a / v_s) along t.
    t.phi = -p.road_friction_coefficient * friction_tanh(w.slip_speed_mps / p.friction_slip_speed_mps);
    // Eq 19 (MODEL.md s7c): a newton of load turns the arm by the lever
    // d = a - c phi = d0 + phi X (the road force's moment less that of the
    // friction it takes out of the span ahead), and the tension ahead of the
    // wheel follows the tension behind it by tau = 1 + phi (b + c) / d. Where
    // the friction would bring d / d0 or tau below kFrictionHold, no finite
    // load balances the arm (Painleve's paradox of a massless wheel on rigid
    // ground), or the band's tensions lose their order (a rising tension
    // behind the wheel lowering the one ahead); the friction is held at the
    // value that keeps both. Each is phi G d0 >= -(1 - kFrictionHold) d0^2,
    // G = X for the lever and (1 - kFrictionHold) X + b + c for tau.
    const Vec2 r_BG = w.p_G - w.p_B;
    const double d0 = cross(r_BG, w.normal);
    const double x = cross(r_BG, w.tangent) - t.c;
    const double floor = -(1.0 - kFrictionHold) * d0 * d0;
    bool held = false;
    for (const double g : {x, (1.0 - kFrictionHold) * x + t.b + t.c})
      if (t.phi * g * d0 < floor) {
        t.phi = floor / (g * d0);
        held = true;
      }
    ev.friction_held += held;
    t.a = cross(r_BG, w.normal + t.phi * w.tangent);  // eq 11 per newton
  }
}

// Wheel kinematics => wheels[i].moment_known_Nm, terms[i].m_known.
// Eq 6 (alpha_0 read as the free angle, stops added; counter-clockwise for a
// trailing arm, clockwise for a leading one) and eq 7 with g restored, the
// arm's own weight at mid-arm. Moments are counter-clockwise.
void Model::suspension_stage(Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  const double weight_w = p.wheel_mass_kg * p.gravity_mps2;
  const double weight_arm = p.arm_mass_kg * p.gravity_mps2;
  for (int i = 0; i < wheel_count(); ++i) {
    WheelState& w = ev.wheels[i];
    w.moment_known_Nm = p.sense(i) * p.suspension_moment_Nm(i, w.alpha_rad, w.alpha_rate_radps) -
                        (w.p_W - w.p_B).x() * (weight_w + 0.5 * weight_arm);
    ev.terms[i].m_known = w.moment_known_Nm;
  }
}

// circles => band: the band's straight path in the chassis frame. False: no path.
bool Model::band_stage(Evaluation& ev) const { return compute_band_path(ev.circles, ev.band); }

// band => terms[i].{b, c}: the tension moments per newton about each pivot
// (eq 14), from the spans' directions where they meet and leave the wheel.
void Model::band_terms(Evaluation& ev) const {
  for (int i = 0; i < wheel_count(); ++i) {
    const Vec2& pivot = vehicle_.p_CB_C[i];
    ev.terms[i].b = cross(ev.band.arrive_m[i] - pivot, -ev.band.arrive_direction[i]);
    ev.terms[i].c = cross(ev.band.depart_m[i + 1] - pivot, ev.band.direction[i + 1]);
  }
}

// Band, wheel penetrations => ground, ground_load, ground_slip_mps,
// on_ground, weighted_segment_m, terms[i].rho_in, band (the spans that rest
// on the ground rewritten, docs/MODEL.md s8b): each lower span's band as a
// taut string over the road, its friction (eq 9 at the slip of eq 10 in the
// middle of its contact) and what the ground does to it per newton.
void Model::track_ground_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                               Evaluation& ev) const {
  ev.on_ground = false;
  if (!ground_road_) return;
  const VehicleParams& p = vehicle_;
  const int n = wheel_count();
  for (int i = 0; i < n; ++i) ev.terms[i].rho_in = 1.0;  // no span on the ground until found
  BandPath& band = ev.band;
  auto ground = [&](const Vec2& chassis_point) { return Vec2(chassis.r_c + chassis.rotation * chassis_point); };
  // A wheel presses the ground in where it is in it: a penalty wheel, or a
  // free wheel below the trajectory within the landing hysteresis.
  auto end_of = [&](int k) {
    const Circle& c = ev.circles[k];
    SpanEnd end{ground(c.centre_m), c.radius_m, false, false, {0.0, 0.0}};
    if (k >= 1 && k <= n) {
      const WheelState& w = ev.wheels[k - 1];
      const WheelMode mode = modes[k - 1];
      end.presses_ground = true;
      // A rigid wheel on the road holds the band at its contact point; a
      // penalty wheel's ground is the pressed ground under the nodes, so that
      // its load does not jump as its penetration falls to 0.
      end.touching = mode == WheelMode::kContact || mode == WheelMode::kHeld;
      end.contact_m = w.p_G;
    }
    return end;
  };
  for (int k = 0; k <= n; ++k) {
    SpanOnGround& span = ev.ground[k];
    find_span_on_ground(*ground_road_, end_of(k), end_of(k + 1), ground(band.depart_m[k]), ground(band.arrive_m[k]),
                        span);
    ev.ground_load[k] = SpanGroundLoad{};
    if (span.count == 0) continue;
    ev.on_ground = true;
    auto local = [&](const Vec2& v) { return Vec2(chassis.rotation.inverse(v)); };
    band.depart_m[k] = local(span.depart_m - chassis.r_c);
    band.arrive_m[k] = local(span.arrive_m - chassis.r_c);
    band.direction[k] = local(span.depart_dir);
    band.arrive_direction[k] = local(span.arrive_dir);
    band.normal[k] = Vec2{band.direction[k].y(), -band.direction[k].x()};
    band.arrive_normal[k] = Vec2{band.arrive_direction[k].y(), -band.arrive_direction[k].x()};
    band.span_m[k] = span.length_m();
    // Eq 9 regularised at the band's slip in the middle of its contact.
    const Vec2& first = span.vertex_m[0];
    const Vec2& last = span.vertex_m[span.count - 1];
    const Vec2 along = span.count > 1 ? Vec2((last - first).normalized()) : Vec2((span.depart_dir + span.arrive_dir).normalized());
    ev.ground_slip_mps[k] = chassis.slip_speed(0.5 * (first + last), along);
    const double phi = -p.road_friction_coefficient * friction_tanh(ev.ground_slip_mps[k] / p.friction_slip_speed_mps);
    span_ground_load(span, phi, kFrictionHold, chassis.r_c, ev.ground_load[k]);
  }
  if (!ev.on_ground) return;
  finish_band_path(ev.circles, band);
  // Eq 13's weight of each span per newton leaving its rear circle: the half
  // wraps at its ends at the tensions there and its pieces at theirs.
  for (int k = 0; k < n + 2; ++k) {
    ev.weighted_segment_m[k] = band.segment_m[k];
    if (k > n || ev.ground[k].count == 0) continue;
    const double rho = ev.ground_load[k].rho;
    ev.weighted_segment_m[k] = 0.5 * ev.circles[k].radius_m * band.wrap_rad[k] + ev.ground_load[k].weighted_length_m +
                               rho * 0.5 * ev.circles[k + 1].radius_m * band.wrap_rad[k + 1];
  }
  for (int i = 0; i < n; ++i) ev.terms[i].rho_in = ev.ground[i].count ? ev.ground_load[i].rho : 1.0;
}

// The chassis accelerations per newton of span tension leaving the rear
// circle of a span on the ground: the ground's force on the band in eq 1
// and its moment about C in eq 2.
ChassisAcc Model::ground_gain(const SpanGroundLoad& load) const {
  return ChassisAcc{load.force_per_N.x() / vehicle_.total_mass_kg(), load.force_per_N.y() / vehicle_.total_mass_kg(),
                    load.moment_per_N_m / vehicle_.chassis_pitch_inertia_kgm2};
}

// terms, band => tension_N, load_N, slack, wheels[i].contact_load_N of held
// wheels, sprocket_torque_Nm: eqs 3, 12, 13 (unilateral, MODEL.md s7a), 19
// (with the wheel inertia on the road when it is kept, s7b). A held wheel
// carries no load, but the load it would carry if it alone went back to
// contact decides when it does, so that is solved first, one held wheel at a
// time (O(N) each). False: the system is singular.
bool Model::tension_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                          Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  const int n = wheel_count();
  TensionInputs inputs = tension_inputs_;
  inputs.prescribed_rear_tension_N = prescribed_tension_N_;
  if (ev.on_ground) {
    inputs.weighted_segment_m = &ev.weighted_segment_m;
    inputs.rho_front = ev.ground[n].count ? ev.ground_load[n].rho : 1.0;
  }
  bool solved = false;  // the inertia's solve leaves the final tensions and loads
  if (inertia_on_road_ && !inertial_loads(chassis, modes, inputs, ev, solved)) return false;
  for (int i = 0; i < n; ++i) {
    ev.wheels[i].contact_load_N = 0.0;
    if (modes[i] != WheelMode::kHeld) continue;
    ev.terms[i].loaded = true;
    BandSlack trial_slack;
    if (!solve_tension_and_loads(ev.terms, ev.band, inputs, ev.tension_ws, ev.trial_tension_N,
                                 ev.contact_load_N, trial_slack))
      return false;
    ev.wheels[i].contact_load_N = ev.contact_load_N[i];
    ev.terms[i].loaded = false;
  }
  if (!solved && !solve_tension_and_loads(ev.terms, ev.band, inputs, ev.tension_ws, ev.tension_N,
                                          ev.load_N, ev.slack))
    return false;
  // The sprocket winds the band from its incoming span (at the tension with
  // which that span meets it) into its outgoing one.
  ev.sprocket_torque_Nm = (p.sprocket_at_front ? ev.tension_N[n + 1] - inputs.rho_front * ev.tension_N[n]
                                               : ev.tension_N[0] - ev.tension_N[n + 1]) *
                          p.sprocket_radius_m;
  return true;
}

// Eq 19 with the inertia kept (MODEL.md s7b): a wheel on the road turns with
// theta''_c, affine in the chassis accelerations q = (a_x, a_y, psi''), so its
// moment balance reads M_tb + M_G + M_tk + a N = sense J_w theta''_c(q),
// while q is affine in the loads (eqs 1-2). The loads are linear in the
// moments, N = u - v T_1 + U q, so q = q_a + q_b T_1 from a 3x3 solve, the
// loads are again affine in T_1 alone, and the band's loop (eq 13 or the slack
// rule) closes exactly as without inertia: tension_N, load_N and slack are
// final (`solved`) when a wheel is on the road. Leaves terms[i].m_known of the
// wheels on the road at the resulting q, for the held wheels' trial solves.
bool Model::inertial_loads(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                           const TensionInputs& inputs, Evaluation& ev, bool& solved) const {
  const VehicleParams& p = vehicle_;
  const int n = wheel_count();
  const double j_w = p.arm_inertia_kgm2();
  auto on_road = [&](int i) { return modes[i] == WheelMode::kContact || modes[i] == WheelMode::kHeld; };
  bool any = false;
  for (int i = 0; i < n; ++i) {
    if (!on_road(i)) continue;
    any = true;
    const WheelState& w = ev.wheels[i];
    // theta''_c at q = 0: the centripetal pivot acceleration alone (s5).
    ev.theta_acc_offset[i] = arm_acceleration_on_trajectory(
        w.arm, -chassis.psi_dot * chassis.psi_dot * (w.p_B - chassis.r_c), w.theta_rate_radps, w.v_W.x(),
        p.arm_length_m, p.sense(i));
    ev.theta_acc_gain[i] = arm_chassis_gain(w, chassis.r_c, p.arm_length_m);
    ev.free_m_known[i] = ev.terms[i].m_known;
  }
  if (!any) return true;
  auto set_inertia_at = [&](const ChassisAcc& q) {
    for (int i = 0; i < n; ++i)
      if (on_road(i))
        ev.terms[i].m_known = ev.free_m_known[i] - p.sense(i) * j_w *
                              (ev.theta_acc_offset[i] + ev.theta_acc_gain[i].dot(q));
  };
  set_inertia_at(ChassisAcc::Zero());
  TensionWorkspace& ws = ev.tension_ws;
  if (!forward_loads(ev.terms, ws)) return false;
  for (int j = 0; j < 3; ++j) {  // U, column by column: the moment -sense J_w dtheta''_c/dq_j
    for (int i = 0; i < n; ++i)
      ev.response_moment_Nm[i] = on_road(i) ? -p.sense(i) * j_w * ev.theta_acc_gain[i](j) : 0.0;
    load_response(ev.terms, ev.response_moment_Nm, ev.load_response_N[j]);
  }
  // q = unloaded + sum_i gain_i N_i with N = u - v T_1 + U q.
  auto u_row = [&](int i) {
    return ChassisAcc{ev.load_response_N[0][i], ev.load_response_N[1][i], ev.load_response_N[2][i]};
  };
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  ChassisAcc rhs_a = unloaded_chassis_acc(chassis, modes, ev), rhs_b = ChassisAcc::Zero();
  for (int i = 0; i < n; ++i) {
    if (!ev.terms[i].loaded) continue;
    const ChassisAcc gain = load_gain(chassis, ev.wheels[i], ev.terms[i]);
    a -= gain * u_row(i).transpose();
    rhs_a += gain * ws.u[i];
    rhs_b -= gain * ws.v[i];
  }
  if (ev.on_ground) {
    // The ground's force on the band is linear in the span tensions
    // T_k = p_k + q_k T_1 + r_k . q (span_tensions of u, v and of U's columns).
    std::array<std::vector<double>, 5>& chain = ev.ground_chain;
    span_tensions(ev.terms, ws.u.data(), ws.v.data(), true, 0.0, 1.0, chain[0].data(), chain[1].data());
    for (int j = 0; j < 3; ++j)
      span_tensions(ev.terms, ev.load_response_N[j].data(), nullptr, false, 0.0, 0.0, chain[2 + j].data(), nullptr);
    for (int k = 0; k <= n; ++k) {
      if (ev.ground[k].count == 0) continue;
      const ChassisAcc gain = ground_gain(ev.ground_load[k]);
      a -= gain * ChassisAcc{chain[2][k], chain[3][k], chain[4][k]}.transpose();
      rhs_a += gain * chain[0][k];
      rhs_b += gain * chain[1][k];
    }
  }
  const Eigen::PartialPivLU<Eigen::Matrix3d> lu(a);
  const ChassisAcc q_a = lu.solve(rhs_a), q_b = lu.solve(rhs_b);
  if (!q_a.allFinite() || !q_b.allFinite()) return false;
  for (int i = 0; i < n; ++i) {
    if (!ev.terms[i].loaded) continue;
    ws.u[i] += u_row(i).dot(q_a);
    ws.v[i] -= u_row(i).dot(q_b);
  }
  if (!close_band_loop(ev.terms, ev.band, inputs, ws, ev.tension_N, ev.load_N, ev.slack)) return false;
  set_inertia_at(q_a + q_b * ev.tension_N[0]);
  solved = true;
  return true;
}

// Eqs 1-2 with every load of a wheel on the road at 0: body damping, gravity,
// the weights' moments about C and the road forces already known (penalty
// wheels). As q = (a_x, a_y, psi'').
ChassisAcc Model::unloaded_chassis_acc(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                                       const Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  const Vec2& r_c = chassis.r_c;
  Vec2 force{-p.damping_x_Ns_per_m * chassis.v_c.x(),
             -p.damping_y_Ns_per_m * chassis.v_c.y() - p.total_mass_kg() * p.gravity_mps2};
  double moment = -p.damping_pitch_Nms_per_rad * chassis.psi_dot;
  auto add_weight = [&](const Vec2& at, double mass_kg) {
    moment += cross(at - r_c, Vec2{0.0, -mass_kg * p.gravity_mps2});
  };
  add_weight(r_c + chassis.rotation * p.p_CS_C, p.sprocket_mass_kg);
  add_weight(r_c + chassis.rotation * p.p_CI_C, p.idler_mass_kg);
  for (int i = 0; i < wheel_count(); ++i) {
    const WheelState& w = ev.wheels[i];
    add_weight(w.p_W, p.wheel_mass_kg);
    add_weight(0.5 * (w.p_B + w.p_W), p.arm_mass_kg);
    if (modes[i] != WheelMode::kPenalty) continue;
    force += w.road_force;
    moment += w.road_moment_B_Nm + cross(w.p_B - r_c, w.road_force);
  }
  force += ev.hull_force;  // s8d
  moment += ev.hull_moment_Nm;
  return ChassisAcc{force.x() / p.total_mass_kg(), force.y() / p.total_mass_kg(),
                    moment / p.chassis_pitch_inertia_kgm2};
}

// The chassis accelerations per newton of a loaded wheel's load: its road
// force n + phi t (eqs 9, 11) in eq 1 and that force's moment about C in eq 2.
ChassisAcc Model::load_gain(const ChassisMotion& chassis, const WheelState& w, const WheelLoadTerms& t) const {
  return chassis_response(vehicle_, chassis.r_c, w.p_G, w.normal + t.phi * w.tangent);
}

// Loads, tensions, road forces => wheels[i].{load, friction, road_force,
// road_moment_B, contact_load of unheld wheels, moment_tension}, chassis_acc,
// pitch_acc, sprocket_power_W, dissipated_W: the whole-vehicle balance, eq 1
// and eq 2 as read in docs/PAPER.md (moments about C at the contact points).
void Model::force_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                        Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  const Vec2& v_c = chassis.v_c;
  const double psi_dot = chassis.psi_dot;
  ChassisAcc q = unloaded_chassis_acc(chassis, modes, ev);
  double dissipated = p.damping_x_Ns_per_m * v_c.x() * v_c.x() +
                      p.damping_y_Ns_per_m * v_c.y() * v_c.y() +
                      p.damping_pitch_Nms_per_rad * psi_dot * psi_dot +
                      tension_inputs_.idler_jump_N * chassis.band_speed_mps;
  for (int i = 0; i < wheel_count(); ++i) {
    WheelState& w = ev.wheels[i];
    if (modes[i] != WheelMode::kPenalty) {
      w.load_N = ev.load_N[i];
      w.friction_N = ev.terms[i].phi * w.load_N;
      w.road_force = w.load_N * w.normal + w.friction_N * w.tangent;
      w.road_moment_B_Nm = cross(w.p_G - w.p_B, w.road_force);
      if (w.load_N != 0.0) q += w.load_N * load_gain(chassis, w, ev.terms[i]);
    }
    if (modes[i] != WheelMode::kHeld) w.contact_load_N = w.load_N;
    // Eq 14: the rear span at the tension with which it meets the wheel.
    const double arriving_N = ev.terms[i].rho_in * ev.tension_N[i];
    w.moment_tension_Nm = ev.terms[i].b * arriving_N + ev.terms[i].c * ev.tension_N[i + 1];
    dissipated += p.suspension_dissipation_W(i, w.alpha_rad, w.alpha_rate_radps) - w.friction_N * w.slip_speed_mps;
  }
  // The ground under the band (s8b): its force at the span tensions, and the
  // power its friction phi N takes at the band's slip.
  ev.ground_force = Vec2{0.0, 0.0};
  if (ev.on_ground)
    for (int k = 0; k <= wheel_count(); ++k) {
      if (ev.ground[k].count == 0) continue;
      const SpanGroundLoad& load = ev.ground_load[k];
      const double t = ev.tension_N[k];
      q += t * ground_gain(load);
      ev.ground_force += t * load.force_per_N;
      dissipated -= load.phi * load.normal_per_N * t * ev.ground_slip_mps[k];
    }
  dissipated += ev.hull_dissipated_W;
  ev.chassis_acc = Vec2{q.x(), q.y()};
  ev.pitch_acc = q.z();
  ev.sprocket_power_W = ev.sprocket_torque_Nm * sprocket_speed_radps_;
  ev.dissipated_W = dissipated;
}

// Moments, chassis accelerations => wheels[i].{free_theta_acc, alpha_acc,
// held_theta_acc}: free (eq 5 with F_N = 0, i.e. eq 20 keeping psi''), with
// the penalty road force (eq 5 in full), and, for contact and held wheels,
// the one that keeps the centre on the trajectory (eq 18 twice
// differentiated; 0 for the others).
void Model::arm_acceleration_stage(const ChassisMotion& chassis, const std::vector<WheelMode>& modes,
                                   Evaluation& ev) const {
  const VehicleParams& p = vehicle_;
  const double j_w = p.arm_inertia_kgm2();
  for (int i = 0; i < wheel_count(); ++i) {
    WheelState& w = ev.wheels[i];
    const double sense = p.sense(i);  // theta turns clockwise for a leading arm
    w.free_theta_acc = sense * (w.moment_known_Nm + w.moment_tension_Nm) / j_w;
    const double road_theta_acc = modes[i] == WheelMode::kPenalty ? sense * w.road_moment_B_Nm / j_w : 0.0;
    w.alpha_acc = w.free_theta_acc + road_theta_acc - sense * ev.pitch_acc;
    w.held_theta_acc = 0.0;
    if (modes[i] == WheelMode::kContact || modes[i] == WheelMode::kHeld) {
      const Vec2 r_B = w.p_B - chassis.r_c;
      const Vec2 a_B = ev.chassis_acc + ev.pitch_acc * perp(r_B) - chassis.psi_dot * chassis.psi_dot * r_B;
      w.held_theta_acc = arm_acceleration_on_trajectory(w.arm, a_B, w.theta_rate_radps, w.v_W.x(),
                                                        p.arm_length_m, sense);
    }
  }
}

void Model::derivatives(const double* y, const std::vector<WheelMode>& modes,
                        const Evaluation& ev, double* ydot) const {
  ydot[0] = y[3];
  ydot[1] = y[4];
  ydot[2] = y[5];
  ydot[3] = ev.chassis_acc.x();
  ydot[4] = ev.chassis_acc.y();
  ydot[5] = ev.pitch_acc;
  for (int i = 0; i < wheel_count(); ++i) {
    const bool free = modes[i] == WheelMode::kAirborne || modes[i] == WheelMode::kPenalty;
    ydot[kChassisStates + 2 * i] = free ? y[kChassisStates + 2 * i + 1] : 0.0;
    ydot[kChassisStates + 2 * i + 1] = free ? ev.wheels[i].alpha_acc : 0.0;
  }
}

void Model::roots(const std::vector<WheelMode>& modes, const Evaluation& ev, double* g) const {
  double* stop = g + contact_root_count();
  for (const ArmStop& k : stops_) {
    const double d = ev.wheels[k.wheel].alpha_rad - k.angle_rad;
    *stop++ = d;
    *stop++ = -d;
  }
  if (penalty_wheels()) return;
  for (int i = 0; i < wheel_count(); ++i) {
    const WheelState& w = ev.wheels[i];
    double* gi = g + kRootsPerWheel * i;
    const double reach_margin = std::min(std::min(w.arm.reach, w.arm.cos_theta) - kReachMargin, w.wall_margin());
    switch (modes[i]) {
      case WheelMode::kContact: {
        const CornerBracket& c = ev.corners[i];
        gi[0] = w.load_N;
        gi[1] = reach_margin;
        gi[2] = std::min(1.0, std::min(w.p_W.x() - c.behind_m, c.ahead_m - w.p_W.x()));
        break;
      }
      case WheelMode::kHeld:
        gi[0] = -w.contact_load_N;
        gi[1] = reach_margin;
        gi[2] = -w.separation();
        break;
      case WheelMode::kAirborne:
        gi[0] = w.gap_m + landing_depth_m_;
        gi[1] = w.arm.cos_theta - kReachMargin;  // a free arm swinging past vertical: stop
        gi[2] = 1.0;
        break;
      case WheelMode::kPenalty:
        gi[0] = gi[1] = gi[2] = 1.0;
        break;
    }
  }
}

void Model::bracket_corners(const std::vector<WheelMode>& modes, Evaluation& ev) const {
  for (int i = 0; i < wheel_count(); ++i) {
    CornerBracket& c = ev.corners[i];
    c = CornerBracket{};
    if (modes[i] != WheelMode::kContact || trajectory_->fit() != TrajectoryFit::kQuintic) continue;
    c.from_m = ev.wheels[i].p_W.x();
    std::tie(c.behind_m, c.ahead_m) = trajectory_->corners_around(c.from_m);
  }
}

void Model::rebracket_corners(Evaluation& ev) const {
  for (CornerBracket& c : ev.corners)
    if (!std::isnan(c.from_m)) std::tie(c.behind_m, c.ahead_m) = trajectory_->corners_around(c.from_m);
}

}  // namespace trackride
