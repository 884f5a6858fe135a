#include "trackride/switching.hpp"

#include <algorithm>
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

long settle_contact_modes(const Model& model, RootFlags fired, std::vector<double>& y,
                          std::vector<WheelMode>& modes, Evaluation& ev) {
  const int n = model.wheel_count();
  const bool trace = std::getenv("TRACKRIDE_TRACE_SWITCHES") != nullptr;
  long changes = 0;
  if (!model.evaluate(y.data(), modes, ev)) throw std::runtime_error("state at the switch is infeasible");
  // Wheels landing in this pass: their impact is applied once the pass has
  // set every mode, so that simultaneous landings share one impulse solve.
  std::vector<bool> landing(n, false);
  auto land = [&] {
    if (std::find(landing.begin(), landing.end(), true) == landing.end()) return;
    apply_landing_impulse(model, landing, modes, y, ev);
    std::fill(landing.begin(), landing.end(), false);
  };
  if (fired) {
    for (int i = 0; i < n; ++i) {
      if (modes[i] == WheelMode::kAirborne && fired[kRootsPerWheel * i + 1])
        throw std::runtime_error(
            "the arm of wheel " + std::to_string(i + 1) +
            " swings past vertical (theta = " + std::to_string(ev.wheels[i].theta_rad) +
            " rad): outside the trailing-arm model, which has no bump stops and no hull "
            "contact; the vehicle has probably fallen into the road");
      const WheelMode next = fired_mode(modes[i], fired + kRootsPerWheel * i, ev.wheels[i], model);
      if (next == modes[i]) continue;
      if (trace)
        std::fprintf(stderr, "root switch wheel %d: %s -> %s\n", i + 1, mode_name(modes[i]),
                     mode_name(next));
      if (next == WheelMode::kAirborne) set_free(y, i, ev.wheels[i]);
      landing[i] = modes[i] == WheelMode::kAirborne && next == WheelMode::kContact;
      modes[i] = next;
      ++changes;
    }
    land();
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
      ++changes;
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
      landing[i] = modes[i] == WheelMode::kAirborne && next == WheelMode::kContact;
      modes[i] = next;
      changed = true;
      ++changes;
    }
    land();
    if (!changed) {
      for (int i = 0; i < n; ++i)  // arms on the road keep their kinematic angle in y
        if (modes[i] == WheelMode::kContact || modes[i] == WheelMode::kHeld) set_free(y, i, ev.wheels[i]);
      return changes;
    }
  }
  throw std::runtime_error("contact modes chatter: the switching rules did not settle");
}

}  // namespace trackride
