// Integrator stage, internal: what the driver loop (integrator.cpp) shares with
// the steppers behind it, trackride's own dopri, ark4 and ark5 (integrator.cpp)
// and SUNDIALS' CVODE and ARKODE (integrator_sundials.cpp, in builds that have
// SUNDIALS).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "trackride/dynamics.hpp"
#include "trackride/integrator.hpp"

namespace trackride {

/// The model as the steppers call it, with the counts the summary reports.
struct Callbacks {
  const Model* model;
  std::vector<WheelMode> modes;
  Evaluation ev;
  long rhs_calls = 0, root_calls = 0;
  long warnings = 0;       // SUNDIALS warnings (e.g. t + h = t), counted, not printed
  std::vector<double> evaluated_y;  // the state `ev` holds, for reuse by the root function
  long reused = 0;         // root calls answered from `ev` (ERK's FSAL stage)
  std::string last_error;  // SUNDIALS' own message, folded into SolverError
  BandSlack last_slack;    // the band's slack at the latest successful right-hand side
  int last_friction_held = 0;  // and its wheels with their friction held (MODEL.md s7c)
  bool last_hull_contact = false;  // and whether the hull touched the road (MODEL.md s8d)
};

struct Counters {
  long steps = 0, error_test_failures = 0, convergence_failures = 0;
  Counters& operator+=(const Counters& o) {
    steps += o.steps;
    error_test_failures += o.error_test_failures;
    convergence_failures += o.convergence_failures;
    return *this;
  }
};

/// One integrator behind the driver loop: set up with the root functions,
/// stepped to an output time, re-initialised after a switch. It integrates the
/// driver's state buffer `y` (state_size doubles) in place, the same buffer in
/// every call.
class Stepper {
 public:
  enum Outcome { kReached, kRoot };
  virtual ~Stepper() = default;
  /// Advances toward t_out; throws SolverError on failure.
  virtual Outcome advance(double t_out, double* y, double& t) = 0;
  virtual void root_info(int* flags) = 0;
  virtual void reinit(double t, double* y) = 0;
  /// Steps and failures since the last reinit (which resets SUNDIALS' counters).
  virtual Counters counters() = 0;
  /// Model evaluations spent locating switches that rhs() did not count
  /// under the root function (dopri: they run through its right-hand side).
  virtual long root_location_evaluations() { return 0; }
  /// Times "auto" handed the run from one of its methods to the other.
  virtual long method_handovers() { return 0; }
};

/// Whether the method is trackride's own (dopri, ark4, ark5: integrator.cpp,
/// in every build) rather than SUNDIALS'.
bool own_stepper(SolverMethod method);

/// CVODE (adams, bdf) or ARKODE (erk) on the buffer y of n doubles. Throws
/// SolverError if SUNDIALS fails to set up, or if the build has none.
std::unique_ptr<Stepper> make_sundials_stepper(double* y, int n, const SolverOptions& options, double duration_s,
                                               int roots, Callbacks& cb);

}  // namespace trackride
