#include "trackride/switching.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "trackride/impact.hpp"

namespace trackride {
namespace {

void set_free(std::vector<double>& y, int i, const WheelState& w) {
  y[kChassisStates + 2 * i] = w.alpha_rad;
  y[kChassisStates + 2 * i + 1] = w.alpha_rate_radps;
}

// Dead bands of the settle rules: a root is located to within round-off, so
// the function that fired is still ~1e-7 N (or so) on the old side; these keep
// a wheel that has just switched from being switched straight back.
constexpr double kLoadBand_N = 1e-3;
constexpr double kSeparationBand = 1e-9;  // rad/s^2

// With the wheel inertia kept, a wheel whose load would turn negative leaves
// the road at once: at zero load its free arm has the trajectory's
// acceleration exactly, and beyond it the free arm separates, so there is no
// held mode (it stands in for the inertia the paper drops).
WheelMode unloaded_mode(bool inertia_on_road) {
  return inertia_on_road ? WheelMode::kAirborne : WheelMode::kHeld;
}

WheelMode next_mode(WheelMode mode, const WheelState& w, const Model& model) {
  switch (mode) {
    case WheelMode::kContact:
      return w.load_N < -kLoadBand_N ? unloaded_mode(model.wheel_inertia_on_road()) : mode;
    case WheelMode::kHeld:
      if (w.contact_load_N > kLoadBand_N) return WheelMode::kContact;
      return w.separation() > kSeparationBand ? WheelMode::kAirborne : mode;
    case WheelMode::kAirborne:  // never onto a wall or a cliff's face
      return w.gap_m < -model.landing_depth_m() && w.wall_margin() > 0.0 ? WheelMode::kContact : mode;
    case WheelMode::kPenalty:
      return mode;
  }
  return mode;
}

// The switch a fired root function asks for (Model::roots lists them).
WheelMode fired_mode(WheelMode mode, const int* r, const WheelState& w, const Model& model) {
  switch (mode) {
    case WheelMode::kContact:
      return r[1] ? WheelMode::kAirborne : r[0] ? unloaded_mode(model.wheel_inertia_on_road()) : mode;
    case WheelMode::kHeld:
      return r[1] || r[2] ? WheelMode::kAirborne : r[0] ? WheelMode::kContact : mode;
    case WheelMode::kAirborne:
      return r[0] && w.wall_margin() > 0.0 ? WheelMode::kContact : mode;
    case WheelMode::kPenalty:
      return mode;
  }
  return mode;
}

}  // namespace

SettledModes settle_contact_modes(const Model& model, RootFlags fired, std::vector<double>& y,
                                  std::vector<WheelMode>& modes, Evaluation& ev) {
  const int n = model.wheel_count();
  const bool trace = std::getenv("TRACKRIDE_TRACE_SWITCHES") != nullptr;
  SettledModes settled;
  if (!model.evaluate(y.data(), modes, ev)) throw std::runtime_error("state at the switch is infeasible");
  // Wheels struck in this pass (landing, or reaching a corner): their impact
  // is applied once the pass has set every mode, so that simultaneous
  // impacts share one impulse solve.
  std::vector<StruckWheel> struck;
  // A landing wheel is struck from its free rate, and must be placed on the
  // curve (eq 18) where it is, just below the curve at its free angle: the
  // warm start eq 18 has, its last solution on the road, may lead to another
  // root far off (found on the M113 coming off a 16 in half-round at walking
  // pace: an arm landing on the back of the obstacle was put nearly vertical
  // on the flat beyond, reach 0.055, and the impulse that made it follow the
  // chassis at 57 times its rate gave the hull 1.26 m/s, 11 g). Where that
  // root is more than kLandingAngle from the free angle, eq 18 is solved
  // again from the free angle.
  constexpr double kLandingAngle = 0.05;  // rad; a landing arm turns by 1e-5 rad onto the curve
  std::vector<std::pair<int, double>> landed;  // wheel, free angle (ground frame)
  auto land = [&](int i, const WheelState& w) {
    struck.push_back({i, free_arm_rate(model, y, i)});
    landed.emplace_back(i, w.theta_rad);
  };
  auto strike = [&] {
    if (struck.empty()) return;
    if (!landed.empty()) {
      // On a copy, so that the warm starts of the impact's own evaluation stay
      // as they were (kept per thread: assigning reuses its storage).
      thread_local Evaluation probe;
      probe = ev;
      if (model.evaluate(y.data(), modes, probe))
        for (const auto& [i, theta] : landed)
          if (std::abs(probe.wheels[i].theta_rad - theta) > kLandingAngle)
            ev.arm_guess[i] = ArmOnTrajectory::at_angle(theta);
    }
    apply_impact(model, struck, modes, y, ev);
    struck.clear();
    landed.clear();
  };
  if (fired) {
    for (int i = 0; i < n; ++i) {
      const int* r = fired + kRootsPerWheel * i;
      // A wheel on the road at a corner of the trajectory (s11b), staying on
      // it: before the corner it turned at its rate on the branch it came
      // along, after it on the next.
      if (modes[i] != WheelMode::kContact || !r[2] || r[0] || r[1]) continue;
      const double x = ev.wheels[i].p_W.x();
      const TrajectoryCorner* c = model.trajectory().corner_nearest(x);
      if (!c) continue;
      const double rate = arm_rate_on_branch(model, ev, i, x >= c->x_m ? c->slope_left : c->slope_right);
      if (!std::isfinite(rate)) continue;  // the arm was tangent to the branch it came along
      if (trace) std::fprintf(stderr, "corner wheel %d at x = %.9f m\n", i + 1, c->x_m);
      struck.push_back({i, rate});
      ++settled.corner_impacts;
    }
    for (int i = 0; i < n; ++i) {
      if (modes[i] == WheelMode::kAirborne && fired[kRootsPerWheel * i + 1])
        throw std::runtime_error(
            "the arm of wheel " + std::to_string(i + 1) +
            " swings past vertical (theta = " + std::to_string(ev.wheels[i].theta_rad) +
            " rad): outside the trailing-arm model, which has no hull contact (and no bump stop on this "
            "arm holds it); the vehicle has probably fallen into the road");
      const WheelMode next = fired_mode(modes[i], fired + kRootsPerWheel * i, ev.wheels[i], model);
      if (next == modes[i]) continue;
      if (trace)
        std::fprintf(stderr, "root switch wheel %d: %s -> %s\n", i + 1, mode_name(modes[i]),
                     mode_name(next));
      if (next == WheelMode::kAirborne) set_free(y, i, ev.wheels[i]);
      if (modes[i] == WheelMode::kAirborne && next == WheelMode::kContact) land(i, ev.wheels[i]);
      modes[i] = next;
      ++settled.switches;
    }
    strike();
  }
  // Each round moves a wheel one step along airborne -> contact -> held ->
  // airborne at most; a consistent set settles within a few rounds. A wheel
  // whose landing was refused (its arm cannot be placed on the curve, as at
  // the foot of a vertical drop, where the centre is below the trajectory's
  // interpolation but not on it) is not landed again at this instant.
  std::vector<bool> landing_refused(n, false);
  for (int round = 0; round <= 4 * n + 4; ++round) {
    if (!model.evaluate(y.data(), modes, ev)) {
      // A wheel put on the road that cannot be placed on the curve (a landing
      // at a fold): it flies on from its last evaluated angle and rate.
      const int i = ev.unreachable_wheel;
      if (i < 0 || modes[i] == WheelMode::kAirborne || modes[i] == WheelMode::kPenalty)
        throw std::runtime_error("the state after a switch is infeasible");
      if (trace) std::fprintf(stderr, "switch wheel %d: cannot reach the curve -> airborne\n", i + 1);
      set_free(y, i, ev.wheels[i]);
      modes[i] = WheelMode::kAirborne;
      landing_refused[i] = true;
      ++settled.switches;
      continue;
    }
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev.wheels[i];
      const WheelMode next = next_mode(modes[i], w, model);
      if (next == modes[i] || (landing_refused[i] && next == WheelMode::kContact)) continue;
      if (trace)
        std::fprintf(stderr, "switch wheel %d: %s -> %s (load %.6g N, contact load %.6g N, "
                     "separation %.6g rad/s^2, gap %.3g m)\n", i + 1, mode_name(modes[i]),
                     mode_name(next), w.load_N, w.contact_load_N, w.separation(), w.gap_m);
      if (next == WheelMode::kAirborne) set_free(y, i, w);
      if (modes[i] == WheelMode::kAirborne && next == WheelMode::kContact) land(i, w);
      modes[i] = next;
      changed = true;
      ++settled.switches;
    }
    strike();
    if (!changed) {
      for (int i = 0; i < n; ++i)  // arms on the road keep their kinematic angle in y
        if (modes[i] == WheelMode::kContact || modes[i] == WheelMode::kHeld) set_free(y, i, ev.wheels[i]);
      model.bracket_corners(modes, ev);
      return settled;
    }
  }
  throw std::runtime_error("contact modes chatter: the switching rules did not settle");
}

}  // namespace trackride
