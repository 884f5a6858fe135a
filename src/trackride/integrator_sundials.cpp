// Integrator stage: SUNDIALS' CVODE (Adams, BDF) and ARKODE (explicit
// Runge-Kutta) behind the driver loop of integrator.cpp (stepper.hpp). Built
// only where SUNDIALS is found; the browser's build has dopri alone.
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "trackride/stepper.hpp"

namespace trackride {
namespace {

// SUNDIALS reports through this instead of printing to stderr, so that a
// failure is one line and warnings are counted in the summary.
void on_sundials_message(int code, const char*, const char*, char* msg, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  if (code > 0)
    ++cb->warnings;
  else
    cb->last_error = msg;
}

int rhs(sunrealtype, N_Vector y, N_Vector ydot, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  ++cb->rhs_calls;
  const double* yv = N_VGetArrayPointer(y);
  cb->evaluated_y.clear();
  if (!cb->model->evaluate(yv, cb->modes, cb->ev)) return 1;  // recoverable: the step is cut
  cb->evaluated_y.assign(yv, yv + N_VGetLength(y));
  cb->last_slack = cb->ev.slack;
  cb->last_friction_held = cb->ev.friction_held;
  cb->last_hull_contact = cb->ev.hull_penetration_m > 0.0;
  double* dv = N_VGetArrayPointer(ydot);
  cb->model->derivatives(yv, cb->modes, cb->ev, dv);
  // Non-finite rates: recoverable, the step is cut (and fails if it persists).
  return std::all_of(dv, dv + N_VGetLength(ydot), [](double v) { return std::isfinite(v); }) ? 0 : 1;
}

// BDF's Jacobian by forward differences, column j with the increment
// sqrt(eps) max(|y_j|, 1) (every state is SI: m, rad, m/s, rad/s, of order
// 0.01 to 100). CVODE's own difference quotients scale a state at zero by its
// error weight and the step size: at the first step (h about 1e-11 s) the
// hanging arm's rate and the chassis rates, all zero, got increments near
// 1e-22, below the rounding of f, and the Jacobian CVODE then keeps for
// up to 50 steps had entries of order 1e9 that were noise. Newton's
// corrections in those directions were suppressed, so BDF drifted off the
// solution without its error test noticing (docs/MODEL.md s13).
int dense_jacobian(sunrealtype t, N_Vector y, N_Vector fy, SUNMatrix jac, void* data, N_Vector y_step,
                   N_Vector f_step, N_Vector) {
  const sunindextype n = N_VGetLength(y);
  const double* yv = N_VGetArrayPointer(y);
  const double* fv = N_VGetArrayPointer(fy);
  double* ys = N_VGetArrayPointer(y_step);
  const double* fs = N_VGetArrayPointer(f_step);
  std::copy(yv, yv + n, ys);
  const double root_eps = std::sqrt(std::numeric_limits<double>::epsilon());
  for (sunindextype j = 0; j < n; ++j) {
    const double inc = root_eps * std::max(std::abs(yv[j]), 1.0);
    ys[j] = yv[j] + inc;
    const double step = ys[j] - yv[j];  // the increment as represented
    const int failed = rhs(t, y_step, f_step, data);
    ys[j] = yv[j];
    if (failed) return 1;  // recoverable: CVODE cuts the step
    double* column = SUNDenseMatrix_Column(jac, j);
    for (sunindextype i = 0; i < n; ++i) column[i] = (fs[i] - fv[i]) / step;
  }
  return 0;
}

int root_fn(sunrealtype, N_Vector y, sunrealtype* g, void* data) {
  auto* cb = static_cast<Callbacks*>(data);
  ++cb->root_calls;
  const double* yv = N_VGetArrayPointer(y);
  // An FSAL method (Dormand-Prince) has just evaluated this very state.
  const bool same = cb->evaluated_y.size() == static_cast<std::size_t>(N_VGetLength(y)) &&
                    std::equal(cb->evaluated_y.begin(), cb->evaluated_y.end(), yv);
  if (same) {
    ++cb->reused;
  } else {
    cb->evaluated_y.clear();
    if (!cb->model->evaluate(yv, cb->modes, cb->ev)) return 1;
    cb->evaluated_y.assign(yv, yv + N_VGetLength(y));
  }
  cb->model->roots(cb->modes, cb->ev, g);
  return 0;
}

void check(int flag, double t, const char* call, std::string (*name)(int)) {
  if (flag < 0) throw SolverError(t, std::string(call) + " failed: " + name(flag));
}

// Names the state component with the largest weighted local error estimate.
std::string component_name(int k) {
  static const char* chassis[] = {"x_m", "y_m", "pitch_rad", "vx_mps", "vy_mps", "pitch_rate_radps"};
  if (k < kChassisStates) return chassis[k];
  const int i = (k - kChassisStates) / 2 + 1;
  return "alpha" + std::to_string(i) + ((k - kChassisStates) % 2 ? "_rate" : "");
}

std::string worst_component(N_Vector y, int n, int (*weights)(void*, N_Vector),
                            int (*errors)(void*, N_Vector), void* mem) {
  N_Vector w = N_VClone(y), e = N_VClone(y);
  std::string out;
  if (w && e && weights(mem, w) == 0 && errors(mem, e) == 0) {
    const double* wv = N_VGetArrayPointer(w);
    const double* ev = N_VGetArrayPointer(e);
    int worst = 0;
    for (int k = 1; k < n; ++k)
      if (std::abs(ev[k] * wv[k]) > std::abs(ev[worst] * wv[worst])) worst = k;
    out = "; largest local error in " + component_name(worst);
  }
  if (w) N_VDestroy(w);
  if (e) N_VDestroy(e);
  return out;
}

// SUNDIALS' last message on one line, e.g. "the error test failed repeatedly".
std::string detail(const Callbacks& cb) {
  std::string m = cb.last_error;
  for (char& ch : m)
    if (ch == '\n') ch = ' ';
  return m.empty() ? "" : " (" + m + ")";
}

// SUNDIALS returns a flag's name in a buffer it mallocs for the caller to free.
std::string owned_name(char* name) {
  std::string out = name ? name : "unknown flag";
  std::free(name);
  return out;
}
std::string cvode_name(int flag) { return owned_name(CVodeGetReturnFlagName(flag)); }
std::string erk_name(int flag) { return owned_name(ERKStepGetReturnFlagName(flag)); }

// What both SUNDIALS steppers hold: the context and the driver's state buffer
// seen as an N_Vector (no copy), and a vector for the dense output's rate.
class SundialsStepper : public Stepper {
 public:
  SundialsStepper(double* y, int n) : n_(n) {
    if (SUNContext_Create(nullptr, &ctx_) != 0) throw SolverError(0, "SUNContext_Create failed");
    y_ = N_VMake_Serial(n, y, ctx_);
    if (!y_) {
      release();
      throw SolverError(0, "N_VMake_Serial failed");
    }
  }
  ~SundialsStepper() override { release(); }
  SundialsStepper(const SundialsStepper&) = delete;
  SundialsStepper& operator=(const SundialsStepper&) = delete;

 protected:
  // The driver integrates one buffer throughout (stepper.hpp).
  N_Vector state(double* y) const {
    if (y != N_VGetArrayPointer(y_)) throw SolverError(0, "the state buffer moved");
    return y_;
  }
  void release() {
    if (y_) N_VDestroy(y_);
    if (ctx_) SUNContext_Free(&ctx_);
    y_ = nullptr;
  }
  int n_;
  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
};

class CvodeStepper final : public SundialsStepper {
 public:
  CvodeStepper(double* yv, int n, const SolverOptions& o, double duration_s, int roots, Callbacks& cb)
      : SundialsStepper(yv, n), cb_(cb) {
    const SUNContext ctx = ctx_;
    const N_Vector y = y_;
    const bool adams = o.method == SolverMethod::kAdams;
    mem_ = CVodeCreate(adams ? CV_ADAMS : CV_BDF, ctx);
    if (!mem_) throw SolverError(0, "CVodeCreate failed");
    check(CVodeInit(mem_, rhs, 0.0, y), 0, "CVodeInit", cvode_name);
    check(CVodeSStolerances(mem_, o.rtol, o.atol), 0, "CVodeSStolerances", cvode_name);
    check(CVodeSetUserData(mem_, &cb), 0, "CVodeSetUserData", cvode_name);
    check(CVodeSetErrHandlerFn(mem_, on_sundials_message, &cb), 0, "CVodeSetErrHandlerFn", cvode_name);
    if (adams) {
      nonlinear_ = SUNNonlinSol_FixedPoint(y, 0, ctx);
      if (!nonlinear_) throw SolverError(0, "SUNNonlinSol_FixedPoint failed");
      check(CVodeSetNonlinearSolver(mem_, nonlinear_), 0, "CVodeSetNonlinearSolver", cvode_name);
    } else {
      matrix_ = SUNDenseMatrix(n_, n_, ctx);
      if (!matrix_) throw SolverError(0, "SUNDenseMatrix failed");
      linear_ = SUNLinSol_Dense(y, matrix_, ctx);
      if (!linear_) throw SolverError(0, "SUNLinSol_Dense failed");
      check(CVodeSetLinearSolver(mem_, linear_, matrix_), 0, "CVodeSetLinearSolver", cvode_name);
      check(CVodeSetJacFn(mem_, dense_jacobian), 0, "CVodeSetJacFn", cvode_name);
    }
    check(CVodeSetMaxNumSteps(mem_, o.max_steps), 0, "CVodeSetMaxNumSteps", cvode_name);
    if (o.max_order > 0) check(CVodeSetMaxOrd(mem_, o.max_order), 0, "CVodeSetMaxOrd", cvode_name);
    check(CVodeSetMaxStep(mem_, o.max_step_s), 0, "CVodeSetMaxStep", cvode_name);
    check(CVodeSetMaxErrTestFails(mem_, kMaxErrorTestFailures), 0, "CVodeSetMaxErrTestFails", cvode_name);
    check(CVodeSetStopTime(mem_, duration_s), 0, "CVodeSetStopTime", cvode_name);
    if (roots > 0) {
      check(CVodeRootInit(mem_, roots, root_fn), 0, "CVodeRootInit", cvode_name);
      std::vector<int> direction(roots, -1);  // every switch: + to -
      check(CVodeSetRootDirection(mem_, direction.data()), 0, "CVodeSetRootDirection", cvode_name);
    }
  }
  ~CvodeStepper() override {
    CVodeFree(&mem_);
    if (nonlinear_) SUNNonlinSolFree(nonlinear_);
    if (linear_) SUNLinSolFree(linear_);
    if (matrix_) SUNMatDestroy(matrix_);
  }
  Outcome advance(double t_out, double* yv, double& t) override {
    const N_Vector y = state(yv);
    const int flag = CVode(mem_, t_out, y, &t, CV_NORMAL);
    if (flag < 0)
      throw SolverError(t, cvode_name(flag) + detail(cb_) +
                               worst_component(y, n_, CVodeGetErrWeights, CVodeGetEstLocalErrors, mem_));
    return flag == CV_ROOT_RETURN ? kRoot : kReached;
  }
  void root_info(int* flags) override {
    check(CVodeGetRootInfo(mem_, flags), 0, "CVodeGetRootInfo", cvode_name);
  }
  void reinit(double t, double* y) override {
    check(CVodeReInit(mem_, t, state(y)), t, "CVodeReInit", cvode_name);
  }
  Counters counters() override {
    Counters c;
    check(CVodeGetNumSteps(mem_, &c.steps), 0, "CVodeGetNumSteps", cvode_name);
    check(CVodeGetNumErrTestFails(mem_, &c.error_test_failures), 0, "CVodeGetNumErrTestFails", cvode_name);
    check(CVodeGetNumNonlinSolvConvFails(mem_, &c.convergence_failures), 0, "CVodeGetNumNonlinSolvConvFails",
          cvode_name);
    return c;
  }

 private:
  Callbacks& cb_;
  void* mem_ = nullptr;
  SUNMatrix matrix_ = nullptr;
  SUNLinearSolver linear_ = nullptr;
  SUNNonlinearSolver nonlinear_ = nullptr;
};

// ARKODE's explicit Runge-Kutta (Dormand-Prince 5(4)): a one-step method, so a
// re-initialisation costs no order ramp; it starts again at the last step size.
class ErkStepper final : public SundialsStepper {
 public:
  ErkStepper(double* yv, int n, const SolverOptions& o, double duration_s, int roots, Callbacks& cb)
      : SundialsStepper(yv, n), cb_(cb) {
    const SUNContext ctx = ctx_;
    const N_Vector y = y_;
    mem_ = ERKStepCreate(rhs, 0.0, y, ctx);
    if (!mem_) throw SolverError(0, "ERKStepCreate failed");
    check(ERKStepSetTableNum(mem_, ARKODE_DORMAND_PRINCE_7_4_5), 0, "ERKStepSetTableNum", erk_name);
    check(ERKStepSStolerances(mem_, o.rtol, o.atol), 0, "ERKStepSStolerances", erk_name);
    check(ERKStepSetUserData(mem_, &cb), 0, "ERKStepSetUserData", erk_name);
    check(ERKStepSetErrHandlerFn(mem_, on_sundials_message, &cb), 0, "ERKStepSetErrHandlerFn", erk_name);
    check(ERKStepSetMaxNumSteps(mem_, o.max_steps), 0, "ERKStepSetMaxNumSteps", erk_name);
    check(ERKStepSetMaxStep(mem_, o.max_step_s), 0, "ERKStepSetMaxStep", erk_name);
    check(ERKStepSetMaxErrTestFails(mem_, kMaxErrorTestFailures), 0, "ERKStepSetMaxErrTestFails", erk_name);
    check(ERKStepSetStopTime(mem_, duration_s), 0, "ERKStepSetStopTime", erk_name);
    if (roots > 0) {
      check(ERKStepRootInit(mem_, roots, root_fn), 0, "ERKStepRootInit", erk_name);
      std::vector<int> direction(roots, -1);
      check(ERKStepSetRootDirection(mem_, direction.data()), 0, "ERKStepSetRootDirection", erk_name);
    }
  }
  ~ErkStepper() override { ERKStepFree(&mem_); }
  Outcome advance(double t_out, double* yv, double& t) override {
    const N_Vector y = state(yv);
    const int flag = ERKStepEvolve(mem_, t_out, y, &t, ARK_NORMAL);
    if (flag < 0)
      throw SolverError(t, erk_name(flag) + detail(cb_) +
                               worst_component(y, n_, ERKStepGetErrWeights, ERKStepGetEstLocalErrors, mem_));
    return flag == ARK_ROOT_RETURN ? kRoot : kReached;
  }
  void root_info(int* flags) override {
    check(ERKStepGetRootInfo(mem_, flags), 0, "ERKStepGetRootInfo", erk_name);
  }
  void reinit(double t, double* y) override {
    double h = 0.0;
    check(ERKStepGetLastStep(mem_, &h), t, "ERKStepGetLastStep", erk_name);
    check(ERKStepReInit(mem_, rhs, t, state(y)), t, "ERKStepReInit", erk_name);
    if (h > 0.0) check(ERKStepSetInitStep(mem_, h), t, "ERKStepSetInitStep", erk_name);
  }
  Counters counters() override {
    Counters c;
    check(ERKStepGetNumSteps(mem_, &c.steps), 0, "ERKStepGetNumSteps", erk_name);
    check(ERKStepGetNumErrTestFails(mem_, &c.error_test_failures), 0, "ERKStepGetNumErrTestFails", erk_name);
    return c;  // explicit: no nonlinear solver to fail
  }

 private:
  Callbacks& cb_;
  void* mem_ = nullptr;
};

}  // namespace

bool solver_method_available(SolverMethod) { return true; }

std::unique_ptr<Stepper> make_sundials_stepper(double* y, int n, const SolverOptions& options, double duration_s,
                                               int roots, Callbacks& cb) {
  if (options.method == SolverMethod::kErk) return std::make_unique<ErkStepper>(y, n, options, duration_s, roots, cb);
  return std::make_unique<CvodeStepper>(y, n, options, duration_s, roots, cb);
}

}  // namespace trackride
