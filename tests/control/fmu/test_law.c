/* A control law in C exported as an FMI 2.0 co-simulation FMU, for ftcmc's tests: the PD law of
 * examples/custom_controller with the same arithmetic in the same order (so its runs give the same
 * bits as the C++ law), plus what the tests need of an FMU: an airspeed hold (the arithmetic of
 * ftcmc's control/airspeed_hold.h), fault-estimate outputs, an error status, a fatal status and a
 * crash at a time given as parameters, and failures on instantiation chosen by files in its resources folder. The
 * modelDescription.xml decides which of its variables an FMU built from it exposes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "control/fmi2.h"

#define EXPORT __attribute__((visibility("default")))

enum {
  IN_P = 0, IN_PHI = 3, IN_VA = 6, IN_PHI_D = 9,
  OUT_CMD = 20, OUT_THROTTLE = 23, OUT_UNSAT = 24, OUT_EST = 27, OUT_GYRO_EST = 30,
  P_KP = 40, P_KD = 41, P_ERROR_AT = 42, P_CRASH_AT = 43, P_EST = 44, P_AS_KP = 45, P_AS_KI = 46, P_FATAL_AT = 47,
  C_DT = 50, C_VA_TRIM = 51, C_ALPHA_TRIM = 52, C_TRIM_DELTA = 53, C_TRIM_THROTTLE = 56, C_MAX = 57, C_G = 60,
  N_VR = 80
};

static const double kPi = 3.141592653589793238462643383279502884;

typedef struct {
  double v[N_VR];
  double integral; /* the airspeed hold's */
  fmi2CallbackFunctions cb;
  int only_once;
} Law;

static int live_instances = 0; /* of this process (guarded by ftcmc for a once-per-process FMU) */

static double wrap_pi(double a) {
  a = fmod(a + kPi, 2 * kPi);
  if (a < 0) a += 2 * kPi;
  return a - kPi;
}

static int has_resource(fmi2String uri, const char* name) {
  char path[4096];
  const char* p = uri;
  if (!p || strncmp(p, "file://", 7) != 0) return 0;
  p += 7;
  snprintf(path, sizeof path, "%s/%s", p, name);
  FILE* f = fopen(path, "r");
  if (f) fclose(f);
  return f != NULL;
}

EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                                     const fmi2CallbackFunctions* cb, fmi2Boolean visible, fmi2Boolean logging) {
  (void)visible, (void)logging;
  if (type != fmi2CoSimulation || strcmp(guid, "{5f0c9d3e-ftcmc-test-law}") != 0) {
    cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "wrong FMU type or GUID '%s'", guid);
    return NULL;
  }
  if (has_resource(resources, "crash_on_instantiate")) {
    volatile int* nowhere = NULL;
    *nowhere = 1;
  }
  if (has_resource(resources, "instantiate_fails")) {
    cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "licence check failed (test FMU)");
    return NULL;
  }
  const int only_once = has_resource(resources, "only_once");
  if (only_once && __atomic_load_n(&live_instances, __ATOMIC_SEQ_CST) > 0) {
    cb->logger(cb->componentEnvironment, name, fmi2Error, "error", "a second instance in one process");
    return NULL;
  }
  Law* l = (Law*)cb->allocateMemory(1, sizeof(Law));
  if (!l) return NULL;
  memcpy((void*)&l->cb, cb, sizeof *cb);
  l->only_once = only_once;
  l->v[P_KP] = 100, l->v[P_KD] = 20;
  l->v[P_ERROR_AT] = -1, l->v[P_CRASH_AT] = -1, l->v[P_FATAL_AT] = -1, l->v[P_EST] = 0.01;
  l->v[P_AS_KP] = 0.05, l->v[P_AS_KI] = 0.02;
  __atomic_add_fetch(&live_instances, 1, __ATOMIC_SEQ_CST);
  return l;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
  Law* l = (Law*)c;
  if (!l) return;
  __atomic_sub_fetch(&live_instances, 1, __ATOMIC_SEQ_CST);
  l->cb.freeMemory(l);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean td, fmi2Real tol, fmi2Real t0, fmi2Boolean sd, fmi2Real t1) {
  (void)c, (void)td, (void)tol, (void)t0, (void)sd, (void)t1;
  return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
  Law* l = (Law*)c;
  for (size_t i = 0; i < n; ++i) {
    if (vr[i] >= N_VR) return fmi2Error;
    value[i] = l->v[vr[i]];
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
  Law* l = (Law*)c;
  for (size_t i = 0; i < n; ++i) {
    if (vr[i] >= N_VR) return fmi2Error;
    l->v[vr[i]] = value[i];
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
  (void)c, (void)vr, (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
  (void)c, (void)vr, (void)value;
  return n == 0 ? fmi2OK : fmi2Error;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_rollback) {
  (void)no_rollback;
  Law* l = (Law*)c;
  double* v = l->v;
  if (v[P_ERROR_AT] >= 0 && t >= v[P_ERROR_AT]) {
    l->cb.logger(l->cb.componentEnvironment, "ftcmc", fmi2Error, "error", "division by zero in the gain schedule at t = %g (test FMU)", t);
    return fmi2Error;
  }
  if (v[P_FATAL_AT] >= 0 && t >= v[P_FATAL_AT]) {
    l->cb.logger(l->cb.componentEnvironment, "ftcmc", fmi2Fatal, "fatal", "the solver's workspace is corrupt (test FMU)");
    return fmi2Fatal;
  }
  if (v[P_CRASH_AT] >= 0 && t >= v[P_CRASH_AT]) {
    volatile int* nowhere = NULL;
    *nowhere = 1;
  }
  /* a = kp (Phi_d - Phi_m) - kd omega_m, the yaw error wrapped */
  double e[3], a[3];
  for (int i = 0; i < 3; ++i) e[i] = v[IN_PHI_D + i] - v[IN_PHI + i];
  e[2] = wrap_pi(e[2]);
  for (int i = 0; i < 3; ++i) a[i] = v[P_KP] * e[i] - v[P_KD] * v[IN_P + i];
  /* delta = delta_trim + G a, clamped to the limits */
  for (int i = 0; i < 3; ++i) {
    const double* g = &v[C_G + 3 * i];
    const double u = v[C_TRIM_DELTA + i] + (g[0] * a[0] + g[1] * a[1] + g[2] * a[2]);
    const double lim = v[C_MAX + i];
    v[OUT_UNSAT + i] = u;
    v[OUT_CMD + i] = u > -lim ? (u < lim ? u : lim) : -lim;
    v[OUT_EST + i] = v[P_EST];
    v[OUT_GYRO_EST + i] = 0.5 * v[P_EST];
  }
  /* the airspeed PI about the trim throttle, integrator held while saturated the way it pushes */
  {
    const double err = v[C_VA_TRIM] - v[IN_VA];
    const double unsat = v[C_TRIM_THROTTLE] + v[P_AS_KP] * err + v[P_AS_KI] * (l->integral + err * h);
    const int push_high = unsat > 1 && err > 0, push_low = unsat < 0 && err < 0;
    if (!push_high && !push_low) l->integral += err * h;
    const double thr = v[C_TRIM_THROTTLE] + v[P_AS_KP] * err + v[P_AS_KI] * l->integral;
    v[OUT_THROTTLE] = thr < 0 ? 0 : (thr > 1 ? 1 : thr);
  }
  return fmi2OK;
}
