#pragma once
// Runs in SIMD lockstep: one thread flies up to W runs at once, their plants integrated together in
// the lanes of one model::PlantBatch (W = 8 with AVX-512, 4 with AVX2). Every other part of a run
// (sensors, law, faults, servos, monitor, history) is its own sim::ClosedLoop, so a run's record is
// the same bits in any lane, at any width, as simulate_point gives it alone. A lane whose run ends
// takes the next run at once; a run that cannot batch (another integrator, another plant model or
// control rate than the batch's, a law whose runs hold a per-process resource) flies alone on the same
// thread. Anything a run throws ends it as a solver failure, as simulate_point records it.
#include <cstddef>
#include <functional>
#include <vector>

#include "model/plant_batch.h"
#include "run/runner.h"

namespace ftcmc::campaign {

/// One run to fly: its request and design point.
struct LockstepJob {
  RunRequest req{0, 0};
  std::vector<double> u;
  std::size_t tag = 0;  ///< the caller's, handed back with the run's record
};

/// What a lockstep thread flew, for ftcmc bench and the tests.
struct LockstepStats {
  long runs = 0;            ///< records emitted
  long batched_runs = 0;    ///< of which flown in the batch's lanes
  long periods = 0;         ///< batch advances
  long lane_periods = 0;    ///< sum over advances of the lanes busy in them
};

/// Flies jobs until next() returns false and every lane has drained, emitting each run's record
/// (in the order the runs end). next fills the job it is given.
LockstepStats fly_lockstep(const CampaignSpec& c, model::SimdIsa isa, const std::function<bool(LockstepJob&)>& next,
                           const std::function<void(RunRecord&&)>& emit);
/// The same, emitting each record with its job's tag.
LockstepStats fly_lockstep(const CampaignSpec& c, model::SimdIsa isa, const std::function<bool(LockstepJob&)>& next,
                           const std::function<void(RunRecord&&, std::size_t tag)>& emit);

}  // namespace ftcmc::campaign
