#include "model/plant_batch.h"

#include "util/error.h"

namespace ftcmc::model {

// Out of line so that no instruction set's unit emits the only copy.
PlantBatch::~PlantBatch() = default;

namespace {

// One lane in plain doubles: the scalar path, the same kernel as the closed loop's.
class PlantBatchScalar final : public PlantBatch {
 public:
  explicit PlantBatchScalar(const PlantStructure& st) : st_(st), lane_{} {}
  int width() const override { return 1; }
  SimdIsa isa() const override { return SimdIsa::Scalar; }
  void set_lane(int, const PlantLane<double>& p, const IcingSchedule& icing) override {
    lane_ = p;
    icing_ = {icing.onset_s, icing.transient_s, icing.eta_final};
  }
  void advance(const double* t, double Ts, int substeps, const double* c, const double* wind, const double* gust,
               double* x) override {
    EnvironmentK<double> env{{wind[0], wind[1], wind[2]}, {gust[0], gust[1], gust[2]}, 0.0};
    const double t1 = t[0] + Ts;
    rk4_advance_k(st_, lane_, icing_, env, ControlsK<double>{c[0], c[1], c[2], c[3]}, t[0], (t1 - t[0]) / substeps, substeps, x);
  }
  void attitude_and_air(const double* x, const double* wind, const double* gust, double* euler, double* air) override {
    attitude_and_air_k<double, 1>(x, wind, gust, euler, air);
  }

 private:
  PlantStructure st_;
  PlantLane<double> lane_;
  IcingK<double> icing_{0, 0, 0};
};

bool cpu_runs(SimdIsa isa) {
#if defined(__x86_64__) && defined(FTCMC_HAVE_X86_KERNELS)
  __builtin_cpu_init();
  if (isa == SimdIsa::Avx2) return __builtin_cpu_supports("avx2");
  if (isa == SimdIsa::Avx512) return __builtin_cpu_supports("avx512f");
#endif
  return isa == SimdIsa::Scalar;
}

}  // namespace

bool simd_isa_available(SimdIsa isa) { return cpu_runs(isa); }

SimdIsa best_simd_isa() {
  if (cpu_runs(SimdIsa::Avx512)) return SimdIsa::Avx512;
  if (cpu_runs(SimdIsa::Avx2)) return SimdIsa::Avx2;
  return SimdIsa::Scalar;
}

int simd_width(SimdIsa isa) {
  switch (isa) {
    case SimdIsa::Avx512: return 8;
    case SimdIsa::Avx2: return 4;
    case SimdIsa::Scalar: break;
  }
  return 1;
}

const char* simd_isa_name(SimdIsa isa) {
  switch (isa) {
    case SimdIsa::Avx512: return "avx512";
    case SimdIsa::Avx2: return "avx2";
    case SimdIsa::Scalar: break;
  }
  return "scalar";
}

SimdIsa parse_simd_isa(const std::string& name) {
  if (name == "auto") return best_simd_isa();
  for (SimdIsa isa : {SimdIsa::Scalar, SimdIsa::Avx2, SimdIsa::Avx512})
    if (name == simd_isa_name(isa)) {
      if (!cpu_runs(isa))
        throw InputError("", 0, "--simd", name + ": this machine (or this build) cannot run it; it runs up to " + simd_isa_name(best_simd_isa()));
      return isa;
    }
  throw InputError("", 0, "--simd", "'" + name + "': expected auto, avx512, avx2 or scalar");
}

std::unique_ptr<PlantBatch> make_plant_batch(SimdIsa isa, const PlantStructure& structure) {
#if defined(FTCMC_HAVE_X86_KERNELS)
  if (isa == SimdIsa::Avx512 && cpu_runs(isa)) return detail::make_plant_batch_avx512(structure);
  if (isa == SimdIsa::Avx2 && cpu_runs(isa)) return detail::make_plant_batch_avx2(structure);
#endif
  if (isa != SimdIsa::Scalar) throw InputError(std::string("SIMD instruction set ") + simd_isa_name(isa) + " is not available here");
  return std::make_unique<PlantBatchScalar>(structure);
}

}  // namespace ftcmc::model
