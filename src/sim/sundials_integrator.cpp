// The one adapter that sees SUNDIALS: ARKODE ERKStep (fixed RK4 table or adaptive) and CVODE (Adams).
#include <arkode/arkode_erkstep.h>
#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <cmath>
#include <string>

#include "sim/integrator.h"
#include "util/error.h"

namespace ftcmc::sim {

namespace {

constexpr int kN = model::StateVec::RowsAtCompileTime;

void check(int flag, const char* what) {
  if (flag < 0) throw SolveError(std::string("SUNDIALS: ") + what + " failed with flag " + std::to_string(flag));
}

class SundialsBase : public Integrator {
 protected:
  SundialsBase() {
    check(SUNContext_Create(nullptr, &ctx_), "SUNContext_Create");
    y_ = N_VNew_Serial(kN, ctx_);
    if (!y_) throw SolveError("SUNDIALS: N_VNew_Serial failed");
  }
  ~SundialsBase() override {
    N_VDestroy(y_);
    SUNContext_Free(&ctx_);
  }
  static int rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user) {
    auto* self = static_cast<SundialsBase*>(user);
    Eigen::Map<const StateVec> x(N_VGetArrayPointer(y));
    StateVec xd;
    (*self->f_)(t, StateVec(x), xd);
    Eigen::Map<StateVec>(N_VGetArrayPointer(ydot)) = xd;
    return xd.allFinite() ? 0 : 1;  // recoverable: the solver may retry with a smaller step
  }
  void load(const StateVec& x) { Eigen::Map<StateVec>(N_VGetArrayPointer(y_)) = x; }
  void store(StateVec& x) const {
    x = Eigen::Map<const StateVec>(N_VGetArrayPointer(y_));
    x.segment<4>(model::idx::e0).normalize();
  }

  SUNContext ctx_ = nullptr;
  N_Vector y_ = nullptr;
  Rhs* f_ = nullptr;
};

class ArkodeIntegrator final : public SundialsBase {
 public:
  ArkodeIntegrator(bool fixed, const IntegratorOptions& opt) : fixed_(fixed), opt_(opt) {
    load(StateVec::Zero());
    mem_ = ERKStepCreate(&SundialsBase::rhs, 0.0, y_, ctx_);
    if (!mem_) throw SolveError("SUNDIALS: ERKStepCreate failed");
    check(ERKStepSetUserData(mem_, this), "ERKStepSetUserData");
    check(ERKStepSetMaxNumSteps(mem_, 1000000), "ERKStepSetMaxNumSteps");
    if (fixed_) {
      // Classic RK4 (ARKODE has no built-in classic RK4 table). SUNDIALS 6.4 takes any table whose
      // last node is c = 1 for first-same-as-last and reuses that stage as the next step's first
      // (fixed in 6.5.0), which is wrong for RK4. A fifth, zero-weight stage at c = 0 defeats that
      // check at the cost of one evaluation per step; the result is classic RK4 to rounding.
      sunrealtype c[5] = {0, 0.5, 0.5, 1, 0};
      sunrealtype A[25] = {0, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 0.5, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0, 0};
      sunrealtype b[5] = {1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6, 0};
      table_ = ARKodeButcherTable_Create(5, 4, 0, c, A, b, nullptr);
      if (!table_) throw SolveError("SUNDIALS: ARKodeButcherTable_Create failed");
      check(ERKStepSetTable(mem_, table_), "ERKStepSetTable");
    } else {
      check(ERKStepSStolerances(mem_, opt_.rtol, opt_.atol), "ERKStepSStolerances");
    }
  }
  ~ArkodeIntegrator() override {
    ERKStepFree(&mem_);
    if (table_) ARKodeButcherTable_Free(table_);
  }
  void integrate(double t0, double t1, StateVec& x, Rhs f) override {
    if (!(t1 > t0)) return;
    f_ = &f;
    load(x);
    check(ERKStepReset(mem_, t0, y_), "ERKStepReset");
    if (fixed_) {
      const int n = std::max(1, static_cast<int>(std::ceil((t1 - t0) / opt_.max_step_s - 1e-9)));
      check(ERKStepSetFixedStep(mem_, (t1 - t0) / n), "ERKStepSetFixedStep");
    }
    check(ERKStepSetStopTime(mem_, t1), "ERKStepSetStopTime");
    sunrealtype tret = t0;
    check(ERKStepEvolve(mem_, t1, y_, &tret, ARK_NORMAL), "ERKStepEvolve");
    store(x);
    f_ = nullptr;
  }

 private:
  bool fixed_;
  IntegratorOptions opt_;
  void* mem_ = nullptr;
  ARKodeButcherTable table_ = nullptr;
};

class CvodeIntegrator final : public SundialsBase {
 public:
  explicit CvodeIntegrator(const IntegratorOptions& opt) {
    load(StateVec::Zero());
    mem_ = CVodeCreate(CV_ADAMS, ctx_);
    if (!mem_) throw SolveError("SUNDIALS: CVodeCreate failed");
    check(CVodeInit(mem_, &SundialsBase::rhs, 0.0, y_), "CVodeInit");
    check(CVodeSetUserData(mem_, this), "CVodeSetUserData");
    check(CVodeSStolerances(mem_, opt.rtol, opt.atol), "CVodeSStolerances");
    check(CVodeSetMaxNumSteps(mem_, 1000000), "CVodeSetMaxNumSteps");
    nls_ = SUNNonlinSol_FixedPoint(y_, 0, ctx_);
    if (!nls_) throw SolveError("SUNDIALS: SUNNonlinSol_FixedPoint failed");
    check(CVodeSetNonlinearSolver(mem_, nls_), "CVodeSetNonlinearSolver");
  }
  ~CvodeIntegrator() override {
    CVodeFree(&mem_);
    SUNNonlinSolFree(nls_);
  }
  void integrate(double t0, double t1, StateVec& x, Rhs f) override {
    if (!(t1 > t0)) return;
    f_ = &f;
    load(x);
    check(CVodeReInit(mem_, t0, y_), "CVodeReInit");  // the input jumped at t0: restart at order 1
    check(CVodeSetStopTime(mem_, t1), "CVodeSetStopTime");
    sunrealtype tret = t0;
    check(CVode(mem_, t1, y_, &tret, CV_NORMAL), "CVode");
    store(x);
    f_ = nullptr;
  }

 private:
  void* mem_ = nullptr;
  SUNNonlinearSolver nls_ = nullptr;
};

}  // namespace

std::unique_ptr<Integrator> make_integrator(IntegratorKind kind, const IntegratorOptions& opt) {
  switch (kind) {
    case IntegratorKind::Rk4: return std::make_unique<Rk4Integrator>(opt.max_step_s);
    case IntegratorKind::ArkodeFixed: return std::make_unique<ArkodeIntegrator>(true, opt);
    case IntegratorKind::ArkodeAdaptive: return std::make_unique<ArkodeIntegrator>(false, opt);
    case IntegratorKind::Cvode: return std::make_unique<CvodeIntegrator>(opt);
  }
  throw SolveError("unknown integrator");
}

IntegratorKind parse_integrator(const std::string& name) {
  if (name == "rk4") return IntegratorKind::Rk4;
  if (name == "arkode") return IntegratorKind::ArkodeFixed;
  if (name == "arkode-adaptive") return IntegratorKind::ArkodeAdaptive;
  if (name == "cvode") return IntegratorKind::Cvode;
  throw InputError("", 0, "integrator", "'" + name + "' is not one of: rk4, arkode, arkode-adaptive, cvode");
}

const char* integrator_name(IntegratorKind k) {
  switch (k) {
    case IntegratorKind::Rk4: return "rk4";
    case IntegratorKind::ArkodeFixed: return "arkode";
    case IntegratorKind::ArkodeAdaptive: return "arkode-adaptive";
    case IntegratorKind::Cvode: return "cvode";
  }
  return "?";
}

}  // namespace ftcmc::sim
