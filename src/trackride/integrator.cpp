#include "trackride/integrator.hpp"

#include "trackride/switching.hpp"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>

namespace trackride {
namespace {

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %.6f s", t);
  return buf;
}

struct Callbacks {
  const Model* model;
  std::vector<WheelMode> modes;
  Evaluation ev;
  long rhs_calls = 0, root_calls = 0;
};

int rhs(sunrealtype, N_Vector y, N_Vector ydot, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  ++cb->rhs_calls;
  const double* yv = N_VGetArrayPointer(y);
  if (!cb->model->evaluate(yv, cb->modes, cb->ev)) return 1;  // recoverable: CVODE cuts the step
  cb->model->derivatives(yv, cb->modes, cb->ev, N_VGetArrayPointer(ydot));
  return 0;
}

int root_fn(sunrealtype, N_Vector y, sunrealtype* g, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  ++cb->root_calls;
  if (!cb->model->evaluate(N_VGetArrayPointer(y), cb->modes, cb->ev)) return 1;
  cb->model->roots(cb->modes, cb->ev, g);
  return 0;
}

// RAII owners of the SUNDIALS objects.
struct Sundials {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  SUNMatrix matrix = nullptr;
  SUNLinearSolver linear = nullptr;
  SUNNonlinearSolver nonlinear = nullptr;
  void* cvode = nullptr;
  ~Sundials() {
    if (cvode) CVodeFree(&cvode);
    if (nonlinear) SUNNonlinSolFree(nonlinear);
    if (linear) SUNLinSolFree(linear);
    if (matrix) SUNMatDestroy(matrix);
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

void check(int flag, double t, const char* call) {
  if (flag < 0)
    throw SolverError(t, std::string(call) + " failed: " + CVodeGetReturnFlagName(flag));
}

// Names the state component with the largest weighted local error estimate.
std::string worst_component(Sundials& s, const Model& model) {
  N_Vector weights = N_VClone(s.y), errors = N_VClone(s.y);
  std::string out;
  if (CVodeGetErrWeights(s.cvode, weights) == CV_SUCCESS &&
      CVodeGetEstLocalErrors(s.cvode, errors) == CV_SUCCESS) {
    const double* w = N_VGetArrayPointer(weights);
    const double* e = N_VGetArrayPointer(errors);
    int worst = 0;
    for (int k = 1; k < model.state_size(); ++k)
      if (std::abs(e[k] * w[k]) > std::abs(e[worst] * w[worst])) worst = k;
    static const char* chassis[] = {"x_m", "y_m", "pitch_rad", "vx_mps", "vy_mps", "pitch_rate_radps"};
    out = "; largest local error in ";
    if (worst < kChassisStates) {
      out += chassis[worst];
    } else {
      const int i = (worst - kChassisStates) / 2 + 1;
      out += (worst - kChassisStates) % 2 ? "alpha" + std::to_string(i) + "_rate" : "alpha" + std::to_string(i);
    }
  }
  N_VDestroy(weights);
  N_VDestroy(errors);
  return out;
}

}  // namespace

SolverError::SolverError(double t_s, const std::string& why)
    : std::runtime_error("solver failed at " + format_time(t_s) + ": " + why), t_s_(t_s) {}

RunResult simulate(const Model& model, const InitialState& start, double duration_s,
                   double output_interval_s, const SolverOptions& options) {
  const int n_state = model.state_size();
  Callbacks cb{&model, start.modes, model.make_evaluation()};
  std::vector<double> y = start.y;
  RunResult result;
  // A wheel the start-up equilibrium left touching at zero load may already be
  // separating: the switching rules decide before the first step.
  try {
    result.stats.contact_switches += settle_contact_modes(model, nullptr, y, cb.modes, cb.ev);
  } catch (const std::runtime_error& e) {
    throw SolverError(0.0, e.what());
  }
  result.samples.reserve(static_cast<std::size_t>(duration_s / output_interval_s) + 2);
  result.samples.push_back({0.0, y, cb.modes});

  const auto wall_start = std::chrono::steady_clock::now();
  Sundials s;
  check(SUNContext_Create(nullptr, &s.ctx), 0, "SUNContext_Create");
  s.y = N_VNew_Serial(n_state, s.ctx);
  std::copy(y.begin(), y.end(), N_VGetArrayPointer(s.y));
  const bool adams = options.method == "adams";
  s.cvode = CVodeCreate(adams ? CV_ADAMS : CV_BDF, s.ctx);
  if (!s.cvode) throw SolverError(0, "CVodeCreate failed");
  check(CVodeInit(s.cvode, rhs, 0.0, s.y), 0, "CVodeInit");
  check(CVodeSStolerances(s.cvode, options.rtol, options.atol), 0, "CVodeSStolerances");
  check(CVodeSetUserData(s.cvode, &cb), 0, "CVodeSetUserData");
  if (adams) {
    s.nonlinear = SUNNonlinSol_FixedPoint(s.y, 0, s.ctx);
    check(CVodeSetNonlinearSolver(s.cvode, s.nonlinear), 0, "CVodeSetNonlinearSolver");
  } else {
    s.matrix = SUNDenseMatrix(n_state, n_state, s.ctx);
    s.linear = SUNLinSol_Dense(s.y, s.matrix, s.ctx);
    check(CVodeSetLinearSolver(s.cvode, s.linear, s.matrix), 0, "CVodeSetLinearSolver");
  }
  check(CVodeSetMaxNumSteps(s.cvode, options.max_steps), 0, "CVodeSetMaxNumSteps");
  if (options.max_order > 0) check(CVodeSetMaxOrd(s.cvode, options.max_order), 0, "CVodeSetMaxOrd");
  check(CVodeSetMaxStep(s.cvode, options.max_step_s), 0, "CVodeSetMaxStep");
  check(CVodeSetStopTime(s.cvode, duration_s), 0, "CVodeSetStopTime");
  check(CVodeRootInit(s.cvode, model.root_count(), root_fn), 0, "CVodeRootInit");
  std::vector<int> direction(model.root_count(), -1);  // every switch: + to -
  check(CVodeSetRootDirection(s.cvode, direction.data()), 0, "CVodeSetRootDirection");
  std::vector<int> root_info(model.root_count());

  long steps_before = 0;
  long output_index = 1;
  double t = 0.0;
  long repeated_roots = 0;
  double last_root_t = -1.0;
  while (t < duration_s) {
    const double t_out = std::min(static_cast<double>(output_index) * output_interval_s, duration_s);
    const int flag = CVode(s.cvode, t_out, s.y, &t, CV_NORMAL);
    if (flag < 0) throw SolverError(t, std::string(CVodeGetReturnFlagName(flag)) + worst_component(s, model));
    double* yv = N_VGetArrayPointer(s.y);
    if (flag == CV_ROOT_RETURN) {
      check(CVodeGetRootInfo(s.cvode, root_info.data()), t, "CVodeGetRootInfo");
      y.assign(yv, yv + n_state);
      if (std::getenv("TRACKRIDE_TRACE_SWITCHES")) {
        std::fprintf(stderr, "root at t = %.9f s:", t);
        for (int k = 0; k < model.root_count(); ++k)
          if (root_info[k]) std::fprintf(stderr, " wheel %d slot %d", k / kRootsPerWheel + 1, k % kRootsPerWheel);
        std::fputc('\n', stderr);
      }
      try {
        result.stats.contact_switches +=
            settle_contact_modes(model, root_info.data(), y, cb.modes, cb.ev);
      } catch (const std::runtime_error& e) {
        throw SolverError(t, e.what());
      }
      repeated_roots = (t - last_root_t < 1e-9) ? repeated_roots + 1 : 0;
      last_root_t = t;
      if (repeated_roots > 50) throw SolverError(t, "switches repeat at one instant (Zeno)");
      std::copy(y.begin(), y.end(), yv);
      long steps = 0;
      CVodeGetNumSteps(s.cvode, &steps);
      steps_before += steps;
      check(CVodeReInit(s.cvode, t, s.y), t, "CVodeReInit");
      ++result.stats.reinitialisations;
      if (t < t_out) continue;
    }
    result.samples.push_back({t, std::vector<double>(yv, yv + n_state), cb.modes});
    ++output_index;
  }
  long steps = 0;
  CVodeGetNumSteps(s.cvode, &steps);
  result.stats.steps = steps_before + steps;
  result.stats.rhs_evaluations = cb.rhs_calls;
  result.stats.root_evaluations = cb.root_calls;
  result.stats.wall_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  return result;
}

}  // namespace trackride
