#pragma once
// The batch of plant_batch.h on Lanes<W, Isa>: included by one translation unit per instruction set,
// each compiled with its own target flags and its own Isa tag (so no symbol is shared between them).
#include "model/plant_batch.h"
#include "util/lanes.h"

namespace ftcmc::model::detail {

// Leaves the upper halves of the vector registers clean on the way out: the caller is baseline SSE
// code, which on Intel cores runs with a false dependency on every register while they are dirty
// (measured: the rest of a lockstep campaign's step 2x slower with AVX2 lanes until this was added;
// GCC's own vzeroupper insertion misses the stores after the kernel returns).
struct CleanUpperOnExit {
  ~CleanUpperOnExit() {
#if defined(__AVX__)
    _mm256_zeroupper();
#endif
  }
};

template <int W, class Isa>
class PlantBatchLanes final : public PlantBatch {
  using L = simd::Lanes<W, Isa>;

 public:
  PlantBatchLanes(const PlantStructure& st, SimdIsa isa) : st_(st), isa_(isa) {
    // Until a lane is set it flies the zero aircraft; its results are never read.
    for (int i = 0; i < W; ++i) set_lane(i, PlantLane<double>{}, IcingSchedule{});
  }
  int width() const override { return W; }
  SimdIsa isa() const override { return isa_; }
  void set_lane(int i, const PlantLane<double>& p, const IcingSchedule& icing) override {
    const CleanUpperOnExit clean;
    put_lane(lanes_, i, p);
    icing_.onset_s.set(i, icing.onset_s);
    icing_.transient_s.set(i, icing.transient_s);
    icing_.eta_final.set(i, icing.eta_final);
  }
  void advance(const double* t, double Ts, int substeps, const double* controls, const double* wind_NED,
               const double* gust_B, double* x) override {
    const CleanUpperOnExit clean;
    L xl[13];
    for (int j = 0; j < 13; ++j) xl[j] = L::load(x + j * W);
    EnvironmentK<L> env;
    for (int j = 0; j < 3; ++j) {
      env.wind_NED[j] = L::load(wind_NED + j * W);
      env.gust_B[j] = L::load(gust_B + j * W);
    }
    env.eta_ice = L(0.0);
    const ControlsK<L> u{L::load(controls), L::load(controls + W), L::load(controls + 2 * W), L::load(controls + 3 * W)};
    const L t0 = L::load(t);
    const L h = ((t0 + L(Ts)) - t0) / L(static_cast<double>(substeps));
    rk4_advance_k(st_, lanes_, icing_, env, u, t0, h, substeps, xl);
    for (int j = 0; j < 13; ++j) xl[j].store(x + j * W);
  }
  void attitude_and_air(const double* x, const double* wind_NED, const double* gust_B, double* euler, double* air) override {
    const CleanUpperOnExit clean;
    attitude_and_air_k<L, W>(x, wind_NED, gust_B, euler, air);
  }

 private:
  PlantStructure st_;
  SimdIsa isa_;
  PlantLane<L> lanes_;
  IcingK<L> icing_;
};

}  // namespace ftcmc::model::detail
