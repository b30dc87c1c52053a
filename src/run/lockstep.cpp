#include "run/lockstep.h"

#include <array>
#include <chrono>
#include <memory>
#include <vector>

#include "control/controller.h"

namespace ftcmc::campaign {

namespace {

constexpr int kMaxLanes = model::kMaxSimdWidth;

struct Lane {
  bool busy = false;
  bool ready = false;  // stepped up to the plant in this period
  int group = -1;      // the law lanes its law steps in, or -1: its step() alone
  LockstepJob job;
  PreparedRun prep;
  sim::ClosedLoopResult result;  // reused run after run: its history keeps its memory
  std::unique_ptr<sim::ClosedLoop> loop;
};

// What runs must share to fly in one batch: the plant model, the period and its RK4 substeps.
struct BatchShape {
  model::PlantStructure plant;
  double Ts = 0;
  int substeps = 0;
  bool operator==(const BatchShape&) const = default;
};
BatchShape shape_of(const sim::Scenario& s) {
  return {model::plant_structure(s.aircraft), 1.0 / s.control_rate_hz, std::max(1, s.plant_steps_per_period)};
}

}  // namespace

LockstepStats fly_lockstep(const CampaignSpec& c, model::SimdIsa isa, const std::function<bool(LockstepJob&)>& next,
                           const std::function<void(RunRecord&&, std::size_t)>& emit) {
  LockstepStats stats;
  const int W = model::simd_width(isa);
  std::array<Lane, kMaxLanes> lanes;
  std::unique_ptr<model::PlantBatch> batch;
  BatchShape shape;
  bool source_open = true;

  auto emit_lane = [&](Lane& L) {
    L.loop.reset();
    L.busy = false;
    ++stats.runs;
    emit(std::move(L.prep.rec), L.job.tag);
  };
  // A throw ends the run as simulate_point records it: a solver failure (the loop, which refers to
  // the scenario, goes first).
  auto fail = [&](Lane& L, const std::exception& e) {
    L.loop.reset();
    L.busy = false;
    record_error(e, L.prep);
    emit_lane(L);
  };
  // A run's end: its record from the result.
  auto finish = [&](Lane& L) {
    const bool batched = L.busy;
    try {
      L.loop->finish();
      record_result(c, L.job.req, L.result, L.prep.rec);
    } catch (const std::exception& e) {
      fail(L, e);
      return;
    }
    if (batched) ++stats.batched_runs;
    emit_lane(L);
  };
  // The laws in SIMD lanes: one set of lanes per kind of law (control::LawLanes::accepts), made by the
  // first law of that kind; a law without lanes (make_lanes gives null) steps alone, in its lane.
  std::vector<std::unique_ptr<control::LawLanes>> groups;
  auto law_group = [&](int i, const control::Controller& law) {
    for (std::size_t g = 0; g < groups.size(); ++g)
      if (groups[g]->accepts(law)) {
        groups[g]->set_lane(i, law);
        return static_cast<int>(g);
      }
    std::unique_ptr<control::LawLanes> made = law.make_lanes(isa);
    if (!made || made->width() != W || !made->accepts(law)) return -1;
    made->set_lane(i, law);
    groups.push_back(std::move(made));
    return static_cast<int>(groups.size() - 1);
  };
  // Starts the next run that batches in lane i, flying those that do not alone on this thread (another
  // integrator or plant shape, or a law that holds a per-process resource for its whole flight); true
  // if one started.
  auto start = [&](int i) {
    Lane& L = lanes[static_cast<std::size_t>(i)];
    while (source_open) {
      if (!next(L.job)) {
        source_open = false;
        break;
      }
      L.prep = prepare_point(c, L.job.u, L.job.req);
      if (!L.prep.scenario) {
        emit_lane(L);
        continue;
      }
      try {
        const sim::Scenario& s = *L.prep.scenario;
        const bool alone = sim::law_is_exclusive(s) || s.integrator != sim::IntegratorKind::Rk4 || (batch && !(shape_of(s) == shape));
        sim::RunOptions opt;
        opt.log = L.job.req.keep_history;
        opt.simd = isa;
        L.loop = std::make_unique<sim::ClosedLoop>(s, opt, L.result);
        if (alone) {
          while (L.loop->step()) {
          }
        } else {
          if (!batch) {
            shape = shape_of(s);
            batch = model::make_plant_batch(isa, shape.plant);
          }
          batch->set_lane(i, model::plant_lane(s.aircraft), s.icing);
          L.group = law_group(i, L.loop->law());
          L.loop->share_clock();
          L.busy = true;
          return true;
        }
      } catch (const std::exception& e) {
        fail(L, e);
        continue;
      }
      // Flown alone, and finished outside the try: what emit throws is the caller's, not a failure
      // of this run (which would be emitted twice).
      finish(L);
    }
    return false;
  };
  // One lane's half step; a throw ends its run as a solver failure.
  auto guarded = [&](Lane& L, bool (sim::ClosedLoop::*half)()) {
    try {
      return ((*L.loop).*half)();
    } catch (const std::exception& e) {
      fail(L, e);
      return false;
    }
  };

  alignas(64) std::array<double, 13 * kMaxLanes> x{};
  alignas(64) std::array<double, kMaxLanes> t{};
  alignas(64) std::array<double, 4 * kMaxLanes> u{};
  alignas(64) std::array<double, 3 * kMaxLanes> wind{}, gust{}, euler{}, air{};
  std::array<control::Controller*, kMaxLanes> laws{};
  std::array<control::ControllerInput, kMaxLanes> ins{};
  std::array<control::ControllerOutput, kMaxLanes> outs;
  for (;;) {
    const auto period0 = std::chrono::steady_clock::now();
    // Each lane's step up to the plant; a lane whose run ends takes the next run at once, and that
    // run's step comes in another round of the same period.
    for (bool again = true; again;) {
      again = false;
      auto ended = [&](Lane& L) {
        if (L.busy) finish(L);
        again = true;
      };
      for (int i = 0; i < W; ++i) {
        Lane& L = lanes[static_cast<std::size_t>(i)];
        if (L.ready || (!L.busy && !start(i))) continue;
        if (L.group < 0) {
          if (guarded(L, &sim::ClosedLoop::begin_step)) L.ready = true;
          else ended(L);
        } else if (guarded(L, &sim::ClosedLoop::sense)) {
          laws[static_cast<std::size_t>(i)] = &L.loop->law();
          ins[static_cast<std::size_t>(i)] = L.loop->law_input();
        } else {
          ended(L);
        }
      }
      for (std::size_t g = 0; g < groups.size(); ++g) {
        std::array<control::Controller*, kMaxLanes> member{};
        bool any = false;
        for (int i = 0; i < W; ++i)
          if (laws[static_cast<std::size_t>(i)] && lanes[static_cast<std::size_t>(i)].group == static_cast<int>(g)) {
            member[static_cast<std::size_t>(i)] = laws[static_cast<std::size_t>(i)];
            any = true;
          }
        if (!any) continue;
        groups[g]->step(member.data(), ins.data(), outs.data());
        for (int i = 0; i < W; ++i) {
          if (!member[static_cast<std::size_t>(i)]) continue;
          laws[static_cast<std::size_t>(i)] = nullptr;
          Lane& L = lanes[static_cast<std::size_t>(i)];
          bool on = false;
          try {
            on = L.loop->act(outs[static_cast<std::size_t>(i)]);
          } catch (const std::exception& e) {
            fail(L, e);
          }
          if (on) L.ready = true;
          else ended(L);
        }
      }
    }
    int busy = 0, any_busy = -1;
    for (int i = 0; i < W; ++i) {
      Lane& L = lanes[static_cast<std::size_t>(i)];
      if (L.busy) {
        ++busy;
        any_busy = i;
      }
      L.ready = false;
    }
    if (busy == 0) break;
    // Gather, advance every lane's plant together, scatter. An idle lane integrates a busy lane's
    // state with its last parameters: numbers never read.
    for (int i = 0; i < W; ++i) {
      const int from = lanes[static_cast<std::size_t>(i)].busy ? i : any_busy;
      const sim::ClosedLoop::PlantIO io = lanes[static_cast<std::size_t>(from)].loop->plant_io();
      t[static_cast<std::size_t>(i)] = io.t;
      for (int j = 0; j < 13; ++j) x[static_cast<std::size_t>(j * W + i)] = (*io.x)[j];
      const double cj[4] = {io.u->delta_e, io.u->delta_a, io.u->delta_r, io.u->delta_t};
      for (int j = 0; j < 4; ++j) u[static_cast<std::size_t>(j * W + i)] = cj[j];
      for (int j = 0; j < 3; ++j) {
        wind[static_cast<std::size_t>(j * W + i)] = io.env->wind_NED[j];
        gust[static_cast<std::size_t>(j * W + i)] = io.env->gust_B[j];
      }
    }
    batch->advance(t.data(), shape.Ts, shape.substeps, u.data(), wind.data(), gust.data(), x.data());
    // The next step's attitude and air data in the lanes too: atan2, asin and sqrt at 1/W the cost.
    batch->attitude_and_air(x.data(), wind.data(), gust.data(), euler.data(), air.data());
    ++stats.periods;
    stats.lane_periods += busy;
    for (int i = 0; i < W; ++i) {
      Lane& L = lanes[static_cast<std::size_t>(i)];
      if (!L.busy) continue;
      model::StateVec& xs = *L.loop->plant_io().x;
      for (int j = 0; j < 13; ++j) xs[j] = x[static_cast<std::size_t>(j * W + i)];
      auto at = [&](const std::array<double, 3 * kMaxLanes>& a, int j) { return a[static_cast<std::size_t>(j * W + i)]; };
      L.loop->set_next_attitude_and_air({at(euler, 0), at(euler, 1), at(euler, 2)}, model::AirData{at(air, 0), at(air, 1), at(air, 2)});
    }
    // The period's wall time, shared by the runs that flew it (their wall-time limit and metric).
    const double share = std::chrono::duration<double>(std::chrono::steady_clock::now() - period0).count() / busy;
    for (int i = 0; i < W; ++i) {
      Lane& L = lanes[static_cast<std::size_t>(i)];
      if (!L.busy) continue;
      L.loop->account_flight_time(share);
      if (!guarded(L, &sim::ClosedLoop::end_step) && L.busy) finish(L);
    }
  }
  return stats;
}

LockstepStats fly_lockstep(const CampaignSpec& c, model::SimdIsa isa, const std::function<bool(LockstepJob&)>& next,
                           const std::function<void(RunRecord&&)>& emit) {
  return fly_lockstep(c, isa, next, [&emit](RunRecord&& r, std::size_t) { emit(std::move(r)); });
}

}  // namespace ftcmc::campaign
