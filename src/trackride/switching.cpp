#include "trackride/switching.hpp"

#include <cstdio>
#include <cstdlib>

namespace trackride {
namespace {

void set_free(std::vector<double>& y, int i, const WheelState& w) {
  y[kChassisStates + 2 * i] = w.alpha_rad;
  y[kChassisStates + 2 * i + 1] = w.alpha_rate_radps;
}

WheelMode next_mode(WheelMode mode, const WheelState& w) {
  switch (mode) {
    case WheelMode::kContact:
      return w.load_N < 0.0 ? WheelMode::kHeld : mode;
    case WheelMode::kHeld:
      if (w.contact_load_N > 0.0) return WheelMode::kContact;
      return w.separation() > 0.0 ? WheelMode::kAirborne : mode;
    case WheelMode::kAirborne:
      return w.gap_m < -kLandingDepth_m ? WheelMode::kContact : mode;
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
  if (fired) {
    for (int i = 0; i < n; ++i) {
      const int* r = fired + kRootsPerWheel * i;
      if (modes[i] != WheelMode::kAirborne && r[1]) {  // the arm can no longer reach the curve
        set_free(y, i, ev.wheels[i]);
        modes[i] = WheelMode::kAirborne;
        ++changes;
      } else if (modes[i] == WheelMode::kAirborne && r[0]) {
        modes[i] = WheelMode::kContact;
        ++changes;
      }
    }
  }
  // Each round moves a wheel one step along airborne -> contact -> held ->
  // airborne at most; a consistent set settles within a few rounds.
  for (int round = 0; round <= 4 * n + 4; ++round) {
    if (!model.evaluate(y.data(), modes, ev))
      throw std::runtime_error("a wheel on the road cannot reach it after a switch");
    bool changed = false;
    for (int i = 0; i < n; ++i) {
      const WheelState& w = ev.wheels[i];
      const WheelMode next = next_mode(modes[i], w);
      if (next == modes[i]) continue;
      if (trace)
        std::fprintf(stderr, "switch wheel %d: %d -> %d (load %.6g N, contact load %.6g N, "
                     "separation %.6g rad/s^2, gap %.3g m)\n", i + 1, static_cast<int>(modes[i]),
                     static_cast<int>(next), w.load_N, w.contact_load_N, w.separation(), w.gap_m);
      if (next == WheelMode::kAirborne) set_free(y, i, w);
      modes[i] = next;
      changed = true;
      ++changes;
    }
    if (!changed) {
      for (int i = 0; i < n; ++i)  // arms on the road keep their kinematic angle in y
        if (modes[i] != WheelMode::kAirborne) set_free(y, i, ev.wheels[i]);
      return changes;
    }
  }
  throw std::runtime_error("contact modes chatter: the switching rules did not settle");
}

}  // namespace trackride
