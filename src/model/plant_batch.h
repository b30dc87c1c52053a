#pragma once
// W runs' plants integrated in lockstep, one per SIMD lane (AVX-512: 8, AVX2: 4, scalar: 1). The
// lanes run the plant kernel of model/plant_kernel.h, so each lane's state is bit for bit the one
// the scalar closed loop computes for that run, whatever the width or the instruction set.
#include <memory>
#include <string>

#include "model/icing.h"
#include "model/plant_kernel.h"

namespace ftcmc::model {

enum class SimdIsa { Scalar, Avx2, Avx512 };
/// The widest batch any instruction set runs (AVX-512: 8 doubles).
inline constexpr int kMaxSimdWidth = 8;

/// The widest instruction set this CPU (and OS) runs, among those the build compiled.
SimdIsa best_simd_isa();
/// Whether this machine can run isa (its kernels compiled in, the CPU and OS supporting it).
bool simd_isa_available(SimdIsa isa);
int simd_width(SimdIsa isa);
const char* simd_isa_name(SimdIsa isa);
/// "auto", "avx512", "avx2" or "scalar" (auto: best_simd_isa()); throws InputError otherwise, or
/// when the machine cannot run the one named.
SimdIsa parse_simd_isa(const std::string& name);

/// One batch of lanes: their parameters, icing schedules, and the RK4 over a control period.
/// Arrays are structure-of-arrays: element j of lane i at [j * width() + i].
class PlantBatch {
 public:
  virtual ~PlantBatch();
  virtual int width() const = 0;
  virtual SimdIsa isa() const = 0;
  /// Lane i flies this aircraft and icing schedule from now on.
  virtual void set_lane(int i, const PlantLane<double>& p, const IcingSchedule& icing) = 0;
  /// Every lane over [t_i, t_i + Ts] in `substeps` RK4 steps, its controls held: x (13 x W) is
  /// advanced in place; t, the controls (4 x W: e, a, r, throttle), wind_NED and gust_B (3 x W).
  virtual void advance(const double* t, double Ts, int substeps, const double* controls, const double* wind_NED,
                       const double* gust_B, double* x) = 0;
  /// Each lane's Euler angles (3 x W) and true air data (Va, alpha, beta: 3 x W) at the state x
  /// (13 x W) in wind_NED and gust_B (3 x W): the bits of model::euler_from_state and
  /// model::air_data, for the next step of the lane's closed loop.
  virtual void attitude_and_air(const double* x, const double* wind_NED, const double* gust_B, double* euler, double* air) = 0;
};

std::unique_ptr<PlantBatch> make_plant_batch(SimdIsa isa, const PlantStructure& structure);

namespace detail {
// One per compiled instruction set (plant_batch_<isa>.cpp); null where the build has none.
std::unique_ptr<PlantBatch> make_plant_batch_avx2(const PlantStructure& structure);
std::unique_ptr<PlantBatch> make_plant_batch_avx512(const PlantStructure& structure);
}  // namespace detail

}  // namespace ftcmc::model
