#include "trackride/integrator.hpp"

#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <algorithm>
#include <cstdlib>
#include <limits>
#include <memory>

#include "trackride/dopri.hpp"
#include "trackride/switching.hpp"

namespace trackride {
namespace {

std::string format_time(double t) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "t = %.6f s", t);
  return buf;
}

std::string format_seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", s);
  return buf;
}


// Beyond this pitch the hull of any tracked vehicle meets the road, which
// neither model represents: the run stops rather than tumble on.
constexpr double kMaxPitchRad = 1.0;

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
};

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

struct Counters {
  long steps = 0, error_test_failures = 0, convergence_failures = 0;
  Counters& operator+=(const Counters& o) {
    steps += o.steps;
    error_test_failures += o.error_test_failures;
    convergence_failures += o.convergence_failures;
    return *this;
  }
};

// One SUNDIALS integrator behind the driver loop: set up with the root
// functions, stepped to an output time, re-initialised after a switch.
class Stepper {
 public:
  enum Outcome { kReached, kRoot };
  virtual ~Stepper() = default;
  /// Advances toward t_out; throws SolverError on failure.
  virtual Outcome advance(double t_out, N_Vector y, double& t) = 0;
  virtual void root_info(int* flags) = 0;
  virtual void reinit(double t, N_Vector y) = 0;
  /// Steps and failures since the last reinit (which resets SUNDIALS' counters).
  virtual Counters counters() = 0;
  /// Model evaluations spent locating switches that rhs() did not count
  /// under the root function (dopri: they run through its right-hand side).
  virtual long root_location_evaluations() { return 0; }
  /// dy/dt of the dense output at t, within the last step taken.
  virtual void derivative(double t, N_Vector dydt) = 0;
};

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

class CvodeStepper final : public Stepper {
 public:
  CvodeStepper(SUNContext ctx, N_Vector y, const SolverOptions& o, double duration_s,
               int roots, Callbacks& cb)
      : n_(static_cast<int>(N_VGetLength(y))), cb_(cb) {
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
  void derivative(double t, N_Vector dydt) override {
    check(CVodeGetDky(mem_, t, 1, dydt), t, "CVodeGetDky", cvode_name);
  }
  Outcome advance(double t_out, N_Vector y, double& t) override {
    const int flag = CVode(mem_, t_out, y, &t, CV_NORMAL);
    if (flag < 0)
      throw SolverError(t, cvode_name(flag) + detail(cb_) +
                               worst_component(y, n_, CVodeGetErrWeights, CVodeGetEstLocalErrors, mem_));
    return flag == CV_ROOT_RETURN ? kRoot : kReached;
  }
  void root_info(int* flags) override {
    check(CVodeGetRootInfo(mem_, flags), 0, "CVodeGetRootInfo", cvode_name);
  }
  void reinit(double t, N_Vector y) override {
    check(CVodeReInit(mem_, t, y), t, "CVodeReInit", cvode_name);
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
  int n_;
  Callbacks& cb_;
  void* mem_ = nullptr;
  SUNMatrix matrix_ = nullptr;
  SUNLinearSolver linear_ = nullptr;
  SUNNonlinearSolver nonlinear_ = nullptr;
};

// ARKODE's explicit Runge-Kutta (Dormand-Prince 5(4)): a one-step method, so a
// re-initialisation costs no order ramp; it starts again at the last step size.
class ErkStepper final : public Stepper {
 public:
  ErkStepper(SUNContext ctx, N_Vector y, const SolverOptions& o, double duration_s, int roots,
             Callbacks& cb)
      : n_(static_cast<int>(N_VGetLength(y))), cb_(cb) {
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
  void derivative(double t, N_Vector dydt) override {
    check(ERKStepGetDky(mem_, t, 1, dydt), t, "ERKStepGetDky", erk_name);
  }
  Outcome advance(double t_out, N_Vector y, double& t) override {
    const int flag = ERKStepEvolve(mem_, t_out, y, &t, ARK_NORMAL);
    if (flag < 0)
      throw SolverError(t, erk_name(flag) + detail(cb_) +
                               worst_component(y, n_, ERKStepGetErrWeights, ERKStepGetEstLocalErrors, mem_));
    return flag == ARK_ROOT_RETURN ? kRoot : kReached;
  }
  void root_info(int* flags) override {
    check(ERKStepGetRootInfo(mem_, flags), 0, "ERKStepGetRootInfo", erk_name);
  }
  void reinit(double t, N_Vector y) override {
    double h = 0.0;
    check(ERKStepGetLastStep(mem_, &h), t, "ERKStepGetLastStep", erk_name);
    check(ERKStepReInit(mem_, rhs, t, y), t, "ERKStepReInit", erk_name);
    if (h > 0.0) check(ERKStepSetInitStep(mem_, h), t, "ERKStepSetInitStep", erk_name);
  }
  Counters counters() override {
    Counters c;
    check(ERKStepGetNumSteps(mem_, &c.steps), 0, "ERKStepGetNumSteps", erk_name);
    check(ERKStepGetNumErrTestFails(mem_, &c.error_test_failures), 0, "ERKStepGetNumErrTestFails", erk_name);
    return c;  // explicit: no nonlinear solver to fail
  }

 private:
  int n_;
  Callbacks& cb_;
  void* mem_ = nullptr;
};

// trackride's own Dormand-Prince stepper (dopri.hpp) behind the same driver
// loop: the switching functions come from each step's last stage, roots are
// located on the continuous extension, and a restart keeps the step size.
class DopriStepper final : public Stepper, private Dopri5::System {
 public:
  DopriStepper(N_Vector y, const SolverOptions& o, double duration_s, int roots, Callbacks& cb)
      : n_(static_cast<int>(N_VGetLength(y))), duration_s_(duration_s), rate_scale_(o.airborne_rate_tolerance_scale),
        cb_(cb), fired_(roots, 0), scale_(n_, 1.0),
        dopri_(n_, roots, {o.rtol, o.atol, o.max_step_s, o.max_steps, 1e-9}, *this) {
    reinit(0.0, y);
  }
  Outcome advance(double t_out, N_Vector y, double& t) override {
    return dopri_.advance(t_out, duration_s_, N_VGetArrayPointer(y), t, fired_.data()) == Dopri5::Outcome::kRoot
               ? kRoot
               : kReached;
  }
  void root_info(int* flags) override { std::copy(fired_.begin(), fired_.end(), flags); }
  void reinit(double t, N_Vector y) override {
    for (int i = 0; i < cb_.model->wheel_count(); ++i)
      scale_[kChassisStates + 2 * i + 1] = cb_.modes[i] == WheelMode::kAirborne ? rate_scale_ : 1.0;
    dopri_.restart(t, N_VGetArrayPointer(y), scale_);
    base_ = {dopri_.steps(), dopri_.rejected_steps(), 0};
  }
  Counters counters() override { return {dopri_.steps() - base_.steps, dopri_.rejected_steps() - base_.error_test_failures, 0}; }
  long root_location_evaluations() override { return dopri_.root_iterations(); }
  void derivative(double t, N_Vector dydt) override { dopri_.derivative(t, N_VGetArrayPointer(dydt)); }

 private:
  bool rhs(const double* y, double* ydot) override {
    ++cb_.rhs_calls;
    if (!cb_.model->evaluate(y, cb_.modes, cb_.ev)) return false;
    cb_.last_slack = cb_.ev.slack;
    cb_.last_friction_held = cb_.ev.friction_held;
    cb_.model->derivatives(y, cb_.modes, cb_.ev, ydot);
    return true;
  }
  void roots(double* g) override { cb_.model->roots(cb_.modes, cb_.ev, g); }

  int n_;
  double duration_s_, rate_scale_;
  Callbacks& cb_;
  std::vector<int> fired_;
  std::vector<double> scale_;
  Dopri5 dopri_;
  Counters base_;
};

struct Context {
  SUNContext ctx = nullptr;
  N_Vector y = nullptr;
  ~Context() {
    if (y) N_VDestroy(y);
    if (ctx) SUNContext_Free(&ctx);
  }
};

const char* signal_name(int sig) {
  switch (sig) {
    case SIGINT: return "SIGINT";
    case SIGTERM: return "SIGTERM";
    default: return "a signal";
  }
}

void trace_roots(double t, const std::vector<int>& flags) {
  std::fprintf(stderr, "root at t = %.9f s:", t);
  for (std::size_t k = 0; k < flags.size(); ++k)
    if (flags[k]) std::fprintf(stderr, " wheel %zu slot %zu", k / kRootsPerWheel + 1, k % kRootsPerWheel);
  std::fputc('\n', stderr);
}

}  // namespace

const char* solver_method_name(SolverMethod method) {
  switch (method) {
    case SolverMethod::kDopri: return "dopri";
    case SolverMethod::kAdams: return "adams";
    case SolverMethod::kBdf: return "bdf";
    case SolverMethod::kErk: return "erk";
  }
  return "?";
}

std::optional<SolverMethod> solver_method_named(const std::string& name) {
  for (SolverMethod m : {SolverMethod::kDopri, SolverMethod::kAdams, SolverMethod::kBdf, SolverMethod::kErk})
    if (name == solver_method_name(m)) return m;
  return std::nullopt;
}

SolverError::SolverError(double t_s, const std::string& why, std::shared_ptr<const RunResult> partial)
    : std::runtime_error("solver failed at " + format_time(t_s) + ": " + why), t_s_(t_s), why_(why),
      partial_(std::move(partial)) {}

void ChassisExtremes::add(double t_s, double y_m, double pitch_rad) {
  if (!any) {
    min_y_m = max_y_m = y_m;
    any = true;
  }
  min_y_m = std::min(min_y_m, y_m);
  max_y_m = std::max(max_y_m, y_m);
  max_abs_pitch_rad = std::max(max_abs_pitch_rad, std::abs(pitch_rad));
  if (t_s < window_start_s - 1e-12) return;
  if (!window_any) {
    window_min_y_m = window_max_y_m = y_m;
    window_min_pitch_rad = window_max_pitch_rad = pitch_rad;
    window_any = true;
  }
  window_min_y_m = std::min(window_min_y_m, y_m);
  window_max_y_m = std::max(window_max_y_m, y_m);
  window_min_pitch_rad = std::min(window_min_pitch_rad, pitch_rad);
  window_max_pitch_rad = std::max(window_max_pitch_rad, pitch_rad);
}

RunResult simulate(const Model& model, const InitialState& start, double duration_s,
                   double output_interval_s, const SolverOptions& options, double extremes_after_s,
                   const RunHooks& hooks) {
  const int n_state = model.state_size();
  Callbacks cb{.model = &model, .modes = start.modes, .ev = model.make_evaluation(),
               .evaluated_y = {}, .last_error = {}, .last_slack = {}};
  std::vector<double> y = start.y;
  RunResult result;
  // A wheel the start-up equilibrium left touching at zero load may already be
  // separating: the switching rules decide before the first step.
  try {
    result.stats.contact_switches += settle_contact_modes(model, nullptr, y, cb.modes, cb.ev);
  } catch (const std::runtime_error& e) {
    throw SolverError(0.0, e.what());
  }
  auto emit = [&](Sample&& sample) {
    if (hooks.sample)
      hooks.sample(sample);
    else
      result.samples.push_back(std::move(sample));
  };
  if (!hooks.sample) result.samples.reserve(static_cast<std::size_t>(duration_s / output_interval_s) + 2);
  result.extremes.window_start_s = extremes_after_s;
  result.extremes.add(0.0, y[1], y[2]);

  const auto wall_start = std::chrono::steady_clock::now();
  Context c;
  if (SUNContext_Create(nullptr, &c.ctx) != 0) throw SolverError(0, "SUNContext_Create failed");
  c.y = N_VNew_Serial(n_state, c.ctx);
  if (!c.y) throw SolverError(0, "N_VNew_Serial failed");
  std::copy(y.begin(), y.end(), N_VGetArrayPointer(c.y));
  std::unique_ptr<Stepper> stepper;
  if (options.method == SolverMethod::kDopri)
    stepper = std::make_unique<DopriStepper>(c.y, options, duration_s, model.active_root_count(), cb);
  else if (options.method == SolverMethod::kErk)
    stepper = std::make_unique<ErkStepper>(c.ctx, c.y, options, duration_s, model.active_root_count(), cb);
  else
    stepper = std::make_unique<CvodeStepper>(c.ctx, c.y, options, duration_s, model.active_root_count(), cb);
  std::vector<int> root_info(model.active_root_count());
  N_Vector rate = nullptr;  // dy/dt at grid points, for hooks.grid
  struct VectorGuard {
    N_Vector& v;
    ~VectorGuard() {
      if (v) N_VDestroy(v);
    }
  } rate_guard{rate};
  const bool trace = std::getenv("TRACKRIDE_TRACE_SWITCHES") != nullptr;

  Counters before;  // over the integrator's earlier lives (each reinit resets them)
  long output_index = 1;
  double t = 0.0;
  long repeated_roots = 0;
  double last_root_t = -1.0;
  auto finish_stats = [&] {
    Counters total = before;
    try {
      total += stepper->counters();
    } catch (const SolverError&) {
      // the statistics of a run that failed are best effort
    }
    result.stats.steps = total.steps;
    result.stats.error_test_failures = total.error_test_failures;
    result.stats.convergence_failures = total.convergence_failures;
    const long locating = stepper->root_location_evaluations();
    result.stats.rhs_evaluations = cb.rhs_calls - locating;
    result.stats.root_evaluations = cb.root_calls - cb.reused + locating;
    result.stats.solver_warnings = cb.warnings;
    result.stats.wall_time_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  };
  try {
    if (hooks.advanced) hooks.advanced(0.0, y.data());
    emit({0.0, y, cb.modes});
    while (t < duration_s) {
      if (options.stop_signal && options.stop_signal->load() != 0)
        throw SolverError(t, std::string("interrupted by ") + signal_name(options.stop_signal->load()));
      if (options.max_wall_s > 0.0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count() >
              options.max_wall_s)
        throw SolverError(t, "wall-clock limit of " + format_seconds(options.max_wall_s) + " s reached");
      const double t_out = std::min(static_cast<double>(output_index) * output_interval_s, duration_s);
      // The limits above are checked, and the extremes tracked, on a grid of
      // kExtremesInterval_s of simulated time (k dt, the same in every run),
      // however sparse the output grid.
      const double grid = (std::floor(t / kExtremesInterval_s + 1e-9) + 1.0) * kExtremesInterval_s;
      // SUNDIALS sizes its first step after a (re)start from the distance to
      // this target: the grid's, never the output instant's, so that neither
      // the steps nor the extremes depend on output_interval_s.
      const double t_target = std::min(t_out, grid);
      const double t_before = t;
      const Stepper::Outcome outcome = stepper->advance(t_target, c.y, t);
      // The slack read at the stepper's latest evaluation, which lies in the
      // step that reached t: slack time is resolved to one step.
      if (cb.last_slack.span >= 0) {
        result.band.slack_time_s += t - t_before;
        result.band.max_slack_m = std::max(result.band.max_slack_m, cb.last_slack.length_m);
      }
      if (cb.last_friction_held > 0) result.friction_held_time_s += t - t_before;
      // solver.max_steps holds over the run (SUNDIALS counts per call).
      if (options.method != SolverMethod::kDopri) {
        const Counters now = stepper->counters();
        if (before.steps + now.steps + before.error_test_failures + now.error_test_failures >= options.max_steps)
          throw SolverError(t, "solver.max_steps (" + std::to_string(options.max_steps) + ") reached");
      }
      double* yv = N_VGetArrayPointer(c.y);
      if (!std::all_of(yv, yv + n_state, [](double v) { return std::isfinite(v); }))
        throw SolverError(t, "the state became non-finite");
      result.extremes.add(t, yv[1], yv[2]);
      // Before a switch re-initialises the stepper, whose dense output then
      // still spans the step that reached t.
      if (hooks.grid && std::abs(t - grid) <= 1e-6 * kExtremesInterval_s) {  // an output instant may round it
        if (!rate) rate = N_VClone(c.y);
        stepper->derivative(t, rate);
        hooks.grid(t, yv, N_VGetArrayPointer(rate));
      }
      if (outcome == Stepper::kRoot) {
        stepper->root_info(root_info.data());
        if (trace) trace_roots(t, root_info);
        y.assign(yv, yv + n_state);
        cb.evaluated_y.clear();  // the settle evaluates other states and modes in cb.ev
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
        before += stepper->counters();
        stepper->reinit(t, c.y);
        ++result.stats.reinitialisations;
      }
      if (hooks.advanced) hooks.advanced(t, yv);
      if (t < t_out) continue;  // a switch or a check point between output instants
      emit({t, std::vector<double>(yv, yv + n_state), cb.modes});
      ++output_index;
      if (std::abs(yv[2]) > kMaxPitchRad)
        throw SolverError(t, "the chassis pitches past 1 rad (57 deg): its hull would strike the road, "
                             "which the model does not have (no hull contact)");
    }
  } catch (const SolverError& e) {
    finish_stats();
    std::string modes = "; wheel modes:";
    for (std::size_t i = 0; i < cb.modes.size(); ++i)
      modes += (i ? ", " : " ") + std::to_string(i + 1) + " " + mode_name(cb.modes[i]);
    throw SolverError(e.t_s(), e.why() + modes, std::make_shared<RunResult>(std::move(result)));
  }
  finish_stats();
  return result;
}

}  // namespace trackride
