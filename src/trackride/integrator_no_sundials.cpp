// Integrator stage in a build without SUNDIALS (the browser's, web/): auto,
// dopri, ark4 and ark5 alone. Scenarios asking for another method are refused as they are read
// (scenario.cpp); this is the backstop for a caller that builds its own.
#include "trackride/stepper.hpp"

namespace trackride {

bool solver_method_available(SolverMethod method) { return own_stepper(method); }

std::unique_ptr<Stepper> make_sundials_stepper(double*, int, const SolverOptions& options, double, int, Callbacks&) {
  throw SolverError(0, std::string("solver.method \"") + solver_method_name(options.method) +
                           "\" needs SUNDIALS, which this build does not have");
}

}  // namespace trackride
