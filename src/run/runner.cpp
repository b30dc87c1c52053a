#include "run/runner.h"

#include "run/lockstep.h"
#include "run/parallel_error.h"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <exception>
#include <filesystem>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "campaign/campaign_file.h"
#include "campaign/model.h"
#include "io/chunk_codec.h"
#include "io/hdf5_file.h"
#include "store/output.h"
#include "store/journal.h"
#include "io/paths.h"
#include "run/progress.h"
#include "sim/scenario_file.h"
#include "util/error.h"
#include "util/bits.h"
#include "util/hash.h"
#include "util/utc_time.h"

namespace ftcmc::campaign {

namespace {

class BoundedQueue {
 public:
  explicit BoundedQueue(std::size_t cap) : cap_(cap) {}
  void push(RunRecord r) {
    std::unique_lock<std::mutex> l(m_);
    not_full_.wait(l, [&] { return q_.size() < cap_; });
    q_.push_back(std::move(r));
    not_empty_.notify_one();
  }
  /// False when closed and drained.
  bool pop(RunRecord& r) {
    std::unique_lock<std::mutex> l(m_);
    not_empty_.wait(l, [&] { return !q_.empty() || closed_; });
    if (q_.empty()) return false;
    r = std::move(q_.front());
    q_.pop_front();
    not_full_.notify_one();
    return true;
  }
  void close() {
    std::lock_guard<std::mutex> l(m_);
    closed_ = true;
    not_empty_.notify_all();
  }

 private:
  std::size_t cap_;
  std::mutex m_;
  std::condition_variable not_full_, not_empty_;
  std::deque<RunRecord> q_;
  bool closed_ = false;
};

}  // namespace

int worker_threads(int requested) {
  return requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
}

DesignSampler campaign_sampler(const CampaignSpec& c) {
  return DesignSampler(c.design, c.seed, c.dispersions.size(), static_cast<std::size_t>(c.runs));
}

RunRecord simulate_run(const CampaignSpec& c, const DesignSampler& sampler, const RunRequest& r) {
  return simulate_point(c, sampler.point(r.run), r);
}

PreparedRun prepare_point(const CampaignSpec& c, const std::vector<double>& u, const RunRequest& req) {
  PreparedRun p;
  p.t0 = std::chrono::steady_clock::now();
  RunRecord& rec = p.rec;
  rec.run = static_cast<std::uint32_t>(req.run);
  rec.variant = req.variant;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) {
    // A parameter of a fault mode this run did not draw does not act: NaN, not a value never flown.
    const auto [m, w] = j < c.active_under.size() ? c.active_under[j] : std::pair<int, int>{-1, -1};
    const bool acts = m < 0 || static_cast<int>(c.dispersions[static_cast<std::size_t>(m)].dist.choice_index(u[static_cast<std::size_t>(m)])) == w;
    rec.inputs.push_back(acts ? c.dispersions[j].dist.value(u[j]) : std::numeric_limits<double>::quiet_NaN());
  }
  rec.t_fail = std::numeric_limits<double>::quiet_NaN();
  rec.metrics.fill(std::numeric_limits<double>::quiet_NaN());
  try {
    p.scenario = c.model->scenario(c.dispersions, u, req.run, req.variant);
    if (req.full_rate) p.scenario->log_rate_hz = p.scenario->control_rate_hz;  // the monitors, not the log, give the metrics
  } catch (const std::exception& e) {
    record_error(e, p);
  }
  return p;
}

void record_error(const std::exception& error, PreparedRun& p) {
  RunRecord& rec = p.rec;
  p.scenario.reset();
  rec.t_fail = 0;
  rec.samples = 0;  // a history half encoded when the throw came is not kept
  rec.chunks.clear();
  rec.metrics[sim::kWallTimeMetric] = std::chrono::duration<double>(std::chrono::steady_clock::now() - p.t0).count();
  if (const auto* e = dynamic_cast<const InputError*>(&error)) {
    // The drawn scenario breaks the scenario's rules (jointly, where the load-time probes of each
    // dispersion and pair could not see it): not flown, and not a failure of the law.
    rec.status = static_cast<std::int32_t>(sim::RunStatus::InvalidInput);
    rec.reason = escaped_excerpt((e->key().empty() ? "" : e->key() + ": ") + e->message(), 95);
    return;
  }
  // Trim or NDO design failed: a result, not a crash. Nothing flew, so no criterion has a margin;
  // the run as a whole has none left (a failure).
  rec.status = static_cast<std::int32_t>(sim::RunStatus::SolverFailure);
  rec.reason = escaped_excerpt(error.what(), 95);
  rec.metrics[static_cast<std::size_t>(sim::metric_index("safety_margin"))] = 0;
}

void record_result(const CampaignSpec& c, const RunRequest& req, const sim::ClosedLoopResult& r, RunRecord& rec) {
  rec.status = static_cast<std::int32_t>(r.status);
  rec.t_fail = r.t_fail_s;
  rec.reason = r.reason;
  rec.metrics = sim::metric_values(r);
  if (req.keep_history && req.retain && req.retain(rec.status) && r.series.size() > 0) {
    // Each channel's row at the campaign's history width, NaN after the run's end, encoded as the
    // file's chunk here, on the worker.
    thread_local std::unique_ptr<io::ChunkEncoder> encoder;
    if (!encoder || encoder->level() != c.output.compression) encoder = std::make_unique<io::ChunkEncoder>(c.output.compression);
    thread_local std::vector<float> row;
    const std::size_t nch = r.series.channels().size(), width = c.output.history_width;
    rec.samples = static_cast<std::uint32_t>(std::min(r.series.size(), width));
    row.assign(width, std::numeric_limits<float>::quiet_NaN());
    rec.chunks.resize(nch);
    for (std::size_t ch = 0; ch < nch; ++ch) {
      const auto& col = r.series.column(ch);
      for (std::size_t i = 0; i < rec.samples; ++i) row[i] = static_cast<float>(col[i]);
      encoder->encode(row.data(), width, rec.chunks[ch]);
    }
  }
}

RunRecord simulate_point(const CampaignSpec& c, const std::vector<double>& u, const RunRequest& req) {
  PreparedRun p = prepare_point(c, u, req);
  if (!p.scenario) return std::move(p.rec);
  try {
    sim::RunOptions opt;
    opt.log = req.keep_history;
    opt.simd = req.simd;
    // A thread's workspace: the result and its history buffers are reused run after run.
    thread_local sim::ClosedLoopResult workspace;
    sim::ClosedLoopResult& r = req.full ? *req.full : workspace;
    sim::simulate_closed_loop(*p.scenario, opt, r);
    record_result(c, req, r, p.rec);
  } catch (const std::exception& e) {
    record_error(e, p);
  }
  return std::move(p.rec);
}

namespace {
// The workers: a dynamic schedule over the range's runs; each run flies every variant not yet done on
// the same draw, and its record goes to the queue. A history is logged only where the retention may
// keep it; failures are known only afterwards, so it is recorded when failures are retained and
// dropped from passing runs.
template <class IsDone>
void fly_range(const CampaignSpec& c, RunRange range, int threads, bool histories, model::SimdIsa isa, BoundedQueue& queue,
               IsDone is_done) {
  // However this ends (a throw included), the queue is closed: the writer then ends too.
  struct CloseAtExit {
    BoundedQueue& q;
    ~CloseAtExit() { q.close(); }
  } close_at_exit{queue};
  const long V = static_cast<long>(c.variants.size());
  const DesignSampler sampler = campaign_sampler(c);
  auto request = [&](long k, long v) {
    RunRequest req{static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(v)};
    req.keep_history = histories && c.output.retention.may_keep(k);
    req.simd = isa;
    if (req.keep_history) req.retain = [&c, k](std::int32_t st) { return c.output.retention.keep(k, sim::is_failure(static_cast<sim::RunStatus>(st))); };
    return req;
  };
  // What a worker throws (bad_alloc; a run's own failures are its record) stops the flight and is
  // rethrown after the region; the queue is then closed, and the writer ends with every record before it.
  ParallelError error;
  if (model::simd_width(isa) > 1) {
    // Lockstep: each thread keeps its lanes full from one shared cursor over (run, variant), in
    // blocks of kBlock runs taken variant by variant, so that a thread's lanes mostly hold runs of
    // one law, which then step together (control::LawLanes). The records are the same in any order.
    constexpr long kBlock = 64;
    const long runs = range.end - range.begin, total = runs * V;
    std::atomic<long> cursor{0};
#pragma omp parallel num_threads(threads)
    error.guard([&] {
      fly_lockstep(
          c, isa,
          [&](LockstepJob& job) {
            for (;;) {
              if (stop_requested() || error.any()) return false;
              const long i = cursor.fetch_add(1);
              if (i >= total) return false;
              const long block = i / (kBlock * V), in_block = i % (kBlock * V);
              const long n = std::min(kBlock, runs - block * kBlock);
              const long k = range.begin + block * kBlock + in_block % n, v = in_block / n;
              if (is_done(k, v)) continue;
              job.req = request(k, v);
              job.u = sampler.point(static_cast<std::uint64_t>(k));
              return true;
            }
          },
          [&](RunRecord&& r) { queue.push(std::move(r)); });
    });
  } else {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (long k = range.begin; k < range.end; ++k) {
      if (stop_requested() || error.any()) continue;
      error.guard([&] {
        for (long v = 0; v < V; ++v) {
          if (is_done(k, v)) continue;
          if (stop_requested() || error.any()) break;
          queue.push(simulate_run(c, sampler, request(k, v)));
        }
      });
    }
  }
  error.rethrow();
}

// The same workers and queue without the output (no histories, a writer that only counts): for
// benchmarks of the output's cost.
RunnerReport run_without_output(const CampaignSpec& c, const RunnerOptions& o, RunnerReport rep, RunRange range,
                                std::chrono::steady_clock::time_point wall0) {
  const int threads = worker_threads(o.threads);
  BoundedQueue queue(static_cast<std::size_t>(4 * threads + 4));
  std::atomic<long> n{0}, failed{0};
  std::thread writer([&] {
    RunRecord r;
    while (queue.pop(r)) {
      ++n;
      if (sim::is_failure(static_cast<sim::RunStatus>(r.status))) ++failed;
    }
  });
  std::exception_ptr flight_error;
  try {
    fly_range(c, range, threads, false, o.simd, queue, [](long, long) { return false; });
  } catch (...) {
    flight_error = std::current_exception();  // the queue is closed: the writer ends
  }
  writer.join();
  if (flight_error) std::rethrow_exception(flight_error);
  rep.simulations_done = n.load();
  rep.failures = failed.load();
  rep.interrupted = stop_requested();
  rep.complete = !rep.interrupted;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}
}  // namespace

RunnerReport run_campaign(const CampaignSpec& spec, const RunnerOptions& o) {
  // A resume goes on in the histories' codec its journal was written in.
  std::optional<CampaignSpec> adopted;
  if (o.resume && o.write_output)
    if (const auto codec = resumed_history_codec(o.out); codec && *codec != spec.output.compression) {
      adopted = spec;
      adopted->output.compression = *codec;
    }
  const CampaignSpec& c = adopted ? *adopted : spec;
  RunnerReport rep;
  const auto wall0 = std::chrono::steady_clock::now();
  const long V = static_cast<long>(c.variants.size());
  const RunRange range = o.range.end > o.range.begin ? o.range : RunRange{0, c.runs};
  rep.total = (range.end - range.begin) * V;
  if (!o.write_output) return run_without_output(c, o, rep, range, wall0);

  SessionOptions so;
  so.out = o.out;
  so.command = o.command;
  so.range = range;
  so.resume = o.resume;
  so.force = o.force;
  so.quiet = o.quiet;
  so.simd = std::string(model::simd_isa_name(o.simd)) + ", " + std::to_string(model::simd_width(o.simd)) + (model::simd_width(o.simd) == 1 ? " lane" : " lanes");
  OutputSession session(c, so);
  if (session.already_complete()) {
    rep.complete = true;
    rep.already_complete = true;
    return rep;
  }
  const std::string& jpath = session.journal_path();
  const Bits& done = session.done();
  const long already = session.already();
  auto is_done = [&](long k, long v) { return done.test(static_cast<std::uint64_t>(k - range.begin) * static_cast<std::uint64_t>(V) + static_cast<std::uint64_t>(v)); };

  const int threads = worker_threads(o.threads);
  BoundedQueue queue(static_cast<std::size_t>(4 * threads + 4));
  JournalWriter* journal = &session.journal();
  const StopSignals signals;

  // The writer: the only thread that appends to the journal. A write that fails (disk full) stops the
  // campaign; the records written before it stay intact.
  std::atomic<long> written{0}, failed{0};
  std::mutex error_m;
  std::string writer_error;
  std::atomic<bool> has_error{false};
  auto fail_io = [&](const std::string& what) {
    const std::lock_guard<std::mutex> l(error_m);
    if (writer_error.empty()) writer_error = what;
    has_error.store(true);
    request_stop();
  };
  // The syncer flushes the journal to the disk once a second, off the writer's path: an fdatasync
  // can take 100 ms on a busy disk, and a writer waiting for it would stall the workers behind a full
  // queue. (A kill -9 loses nothing either way: the kernel has every written record.)
  std::mutex sync_m;
  std::condition_variable sync_cv;
  bool writing = true;
  std::thread syncer([&] {
    std::unique_lock<std::mutex> l(sync_m);
    while (writing) {
      sync_cv.wait_for(l, std::chrono::seconds(1), [&] { return !writing; });
      try {
        journal->sync();
      } catch (const std::exception& e) {
        fail_io(e.what());
      }
    }
  });
  Progress progress("campaign", o.quiet, rep.total, already);
  std::thread writer([&] {
    RunRecord r;
    while (queue.pop(r)) {
      if (has_error.load()) continue;  // drain, so that no worker blocks
      try {
        journal->append(r);
        ++written;
        if (sim::is_failure(static_cast<sim::RunStatus>(r.status))) ++failed;
        progress.update(written.load(), std::to_string(failed.load()) + " failed");
      } catch (const std::exception& e) {
        fail_io(e.what());
      }
    }
  });

  // A worker's exception (fly_range closed the queue first) is rethrown once the records before it
  // are on the disk, with where they are.
  std::optional<std::string> flight_error;
  try {
    fly_range(c, range, threads, true, o.simd, queue, is_done);
  } catch (const std::exception& e) {
    flight_error = e.what();
  } catch (...) {
    flight_error = "an exception of unknown type";
  }
  writer.join();
  {
    const std::lock_guard<std::mutex> l(sync_m);
    writing = false;
  }
  sync_cv.notify_all();
  syncer.join();
  if (!has_error.load()) {
    try {
      journal->sync();
    } catch (const std::exception& e) {
      fail_io(e.what());
    }
  }
  session.close_journal();
  progress.finish();

  rep.simulations_done = written.load();
  rep.failures = failed.load();
  rep.interrupted = stop_requested() && !has_error.load();
  if (has_error.load())
    throw IoError(writer_error + io::free_space_note(jpath) + ". The " + std::to_string(already + rep.simulations_done) + " runs recorded before are kept in " +
                  jpath + "; free some space and continue with --resume");
  if (flight_error)
    throw std::runtime_error("a worker stopped the campaign: " + *flight_error + ". The " + std::to_string(already + rep.simulations_done) +
                             " runs recorded before are kept in " + jpath + "; continue with --resume");

  const AssemblyReport ar = session.assemble();
  rep.complete = ar.complete;
  rep.records = ar.records;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}

}  // namespace ftcmc::campaign
