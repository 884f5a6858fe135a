// Integrator stage in a build without SUNDIALS (the browser's, web/): dopri
// alone. Scenarios asking for another method are refused as they are read
// (scenario.cpp); this is the backstop for a caller that builds its own.
#include "trackride/stepper.hpp"

namespace trackride {

bool solver_method_available(SolverMethod method) {
  return method == SolverMethod::kDopri || method == SolverMethod::kArk4 || method == SolverMethod::kArk5;
}

std::unique_ptr<Stepper> make_sundials_stepper(double*, int, const SolverOptions& options, double, int, Callbacks&) {
  throw SolverError(0, std::string("solver.method \"") + solver_method_name(options.method) +
                           "\" needs SUNDIALS, which this build does not have");
}

}  // namespace trackride
