#include "campaign/runner.h"

#include <omp.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <mutex>
#include <set>
#include <thread>

#include "io/campaign_file.h"
#include "io/campaign_output.h"
#include "io/journal.h"
#include "io/paths.h"
#include "io/scenario_file.h"
#include "util/error.h"
#include "util/utc_time.h"

namespace ftcmc::campaign {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) { g_stop.store(true); }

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

std::string fmt_time(double s) {
  char b[32];
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  return b;
}

}  // namespace

std::string journal_path(const std::string& out) { return out + ".journal"; }

DesignSampler campaign_sampler(const CampaignSpec& c) {
  return DesignSampler(c.design, c.seed, c.dispersions.size(), static_cast<std::size_t>(c.runs));
}

RunRecord simulate_run(const CampaignSpec& c, const DesignSampler& sampler, std::uint64_t k, std::uint32_t vi,
                       io::SourceCache& cache, bool keep_history, sim::ClosedLoopResult* full, bool full_rate) {
  const std::vector<double> u = sampler.point(k);
  RunRecord rec;
  rec.run = static_cast<std::uint32_t>(k);
  rec.variant = vi;
  for (std::size_t j = 0; j < c.dispersions.size(); ++j) rec.inputs.push_back(c.dispersions[j].dist.value(u[j]));
  rec.t_fail = std::numeric_limits<double>::quiet_NaN();
  rec.metrics.fill(std::numeric_limits<double>::quiet_NaN());
  const auto t0 = std::chrono::steady_clock::now();
  try {
    sim::Scenario s = io::campaign_scenario(c, run_overrides(c, u), c.variants[vi], k, &cache);
    if (full_rate) s.log_rate_hz = s.control_rate_hz;  // the monitors, not the log, give the metrics
    sim::RunOptions opt;
    opt.log = keep_history;
    // The NDO gains depend only on the requested poles: design them once per thread and poles.
    thread_local std::vector<std::pair<observer::NdoDesignRequest, observer::NdoDesign>> designs;
    const auto& rq = s.controller.ndo;
    const auto same = [&](const observer::NdoDesignRequest& a) {
      return a.poles_per_channel == rq.poles_per_channel && a.match == rq.match && a.tolerance == rq.tolerance;
    };
    auto it = std::find_if(designs.begin(), designs.end(), [&](const auto& d) { return same(d.first); });
    if (it == designs.end()) {
      designs.emplace_back(rq, observer::design_ndo(rq));
      it = designs.end() - 1;
    }
    opt.ndo_design = &it->second;
    // A thread's workspace: the result and its history buffers are reused run after run.
    thread_local sim::ClosedLoopResult workspace;
    sim::ClosedLoopResult& r = full ? *full : workspace;
    sim::simulate_closed_loop(s, opt, r);
    rec.status = static_cast<std::int32_t>(r.status);
    rec.t_fail = r.t_fail_s;
    rec.reason = r.reason;
    rec.metrics = metric_values(r.metrics);
    rec.metrics[22] = r.t_end_s;
    rec.metrics[23] = r.trim.alpha;
    rec.metrics[24] = r.trim.controls.delta_t;
    if (keep_history && r.series.size() > 0) {
      const std::size_t nch = r.series.channels().size();
      rec.samples = static_cast<std::uint32_t>(r.series.size());
      rec.history.resize(rec.samples * nch);
      for (std::size_t ch = 0; ch < nch; ++ch) {
        const auto& col = r.series.column(ch);
        for (std::size_t i = 0; i < rec.samples; ++i) rec.history[i * nch + ch] = static_cast<float>(col[i]);
      }
    }
  } catch (const std::exception& e) {
    // Trim or NDO design failed, or the drawn scenario is invalid: a result, not a crash.
    rec.status = static_cast<std::int32_t>(sim::RunStatus::SolverFailure);
    rec.t_fail = 0;
    rec.reason = std::string(e.what()).substr(0, 95);
    rec.metrics[21] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return rec;
}

namespace {
// The same parallel loop and queue, with a writer that only counts: for benchmarks of the output cost.
RunnerReport run_without_output(const CampaignSpec& c, const RunnerOptions& o, io::SourceCache& cache, RunnerReport rep,
                                std::chrono::steady_clock::time_point wall0) {
  const long V = static_cast<long>(c.variants.size());
  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  BoundedQueue queue(static_cast<std::size_t>(4 * threads + 4));
  const DesignSampler sampler = campaign_sampler(c);
  std::atomic<long> n{0}, failed{0};
  std::thread writer([&] {
    RunRecord r;
    while (queue.pop(r)) {
      ++n;
      if (r.status != 0) ++failed;
    }
  });
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long k = 0; k < c.runs; ++k)
    for (long v = 0; v < V; ++v)
      queue.push(simulate_run(c, sampler, static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(v), cache, false));
  queue.close();
  writer.join();
  rep.simulations_done = n.load();
  rep.failures = failed.load();
  rep.complete = true;
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}
}  // namespace

RunnerReport run_campaign(const CampaignSpec& c, const RunnerOptions& o, io::SourceCache& cache) {
  namespace fs = std::filesystem;
  RunnerReport rep;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::string jpath = journal_path(o.out);
  const long V = static_cast<long>(c.variants.size());
  rep.total = c.runs * V;

  if (!o.write_output) return run_without_output(c, o, cache, rep, wall0);
  {  // temporary files of an assembly that a kill interrupted: never read, so removed
    const fs::path p(o.out);
    const fs::path dir = p.parent_path().empty() ? fs::path(".") : p.parent_path();
    const std::string stem = p.filename().string() + ".tmp-";
    std::error_code ec;
    if (fs::is_directory(dir, ec))
      for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().rfind(stem, 0) == 0) fs::remove(e.path(), ec);
  }
  if (o.force) {
    fs::remove(o.out);
    fs::remove(jpath);
  } else if (!o.resume && (fs::exists(o.out) || fs::exists(jpath))) {
    throw InputError(o.out, 0, "--out", "output exists; pass --resume to continue it or --force to overwrite");
  }
  if (fs::exists(o.out) && !fs::exists(jpath) && o.resume) {
    rep.complete = true;  // assembled earlier and its journal removed: nothing left to run
    if (!o.quiet) std::fprintf(stderr, "ftcmc campaign: %s is complete; nothing to resume\n", o.out.c_str());
    return rep;
  }
  {  // the output must be writable before any run starts
    const fs::path dir = fs::path(o.out).parent_path();
    if (!dir.empty() && !fs::is_directory(dir)) throw InputError(o.out, 0, "--out", "folder does not exist");
    if (::access(dir.empty() ? "." : dir.c_str(), W_OK) != 0) throw InputError(o.out, 0, "--out", "folder is not writable");
  }

  // Provenance: the campaign hash binds the journal to the effective campaign and scenario.
  io::CampaignProvenance prov;
  const std::string hashed = c.effective_text + "\n--scenario--\n" + c.scenario_text;
  prov.hash = io::fnv1a64(hashed.data(), hashed.size());
  {
    io::IniDoc sd = io::IniDoc::parse_string(c.scenario_text, c.scenario_path);
    const sim::Scenario base = io::read_scenario(sd, io::parent_dir(c.scenario_path), &cache);
    prov.aircraft_text = cache.text(base.aircraft.source_path);
    prov.kprime_text = cache.text(base.aircraft.icing_kprime_path);
  }

  std::set<std::pair<std::uint32_t, std::uint32_t>> done;
  io::JournalHeader hdr{prov.hash, utc_now(), static_cast<std::uint32_t>(c.dispersions.size()), static_cast<std::uint32_t>(V),
                        static_cast<std::uint32_t>(sim::closed_loop_channels().size())};
  std::uint64_t valid_end = 0;
  const bool resuming = o.resume && fs::exists(jpath);
  if (resuming) {
    const io::JournalScan js = io::scan_journal(jpath);
    if (js.header.campaign_hash != prov.hash)
      throw InputError(o.out, 0, "--resume", "the journal " + jpath + " belongs to a different campaign (hash differs)");
    hdr.created = js.header.created;
    valid_end = js.valid_end;
    for (const auto& e : js.entries) done.insert({e.run, e.variant});
  }
  prov.created = hdr.created;

  // Work: the runs with at least one variant missing.
  std::vector<long> pending;
  for (long k = 0; k < c.runs; ++k)
    for (long v = 0; v < V; ++v)
      if (!done.count({static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(v)})) {
        pending.push_back(k);
        break;
      }
  const long already = static_cast<long>(done.size());

  const int threads = o.threads > 0 ? o.threads : static_cast<int>(std::thread::hardware_concurrency());
  BoundedQueue queue(static_cast<std::size_t>(4 * threads + 4));
  const DesignSampler sampler = campaign_sampler(c);
  io::JournalWriter journal(jpath, hdr, resuming, valid_end);

  g_stop.store(false);
  struct sigaction sa {}, old_int {}, old_term {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int);
  sigaction(SIGTERM, &sa, &old_term);

  // The writer: the only thread that touches the output.
  std::atomic<long> written{0}, failed{0};
  std::thread writer([&] {
    RunRecord r;
    auto last_sync = std::chrono::steady_clock::now(), last_line = last_sync;
    const bool tty = ::isatty(2);
    while (queue.pop(r)) {
      journal.append(r);
      ++written;
      if (r.status != 0) ++failed;
      const auto now = std::chrono::steady_clock::now();
      if (now - last_sync > std::chrono::seconds(1)) {
        journal.sync();
        last_sync = now;
      }
      if (!o.quiet && (tty ? now - last_line > std::chrono::milliseconds(200) : now - last_line > std::chrono::seconds(10))) {
        last_line = now;
        const double el = std::chrono::duration<double>(now - wall0).count();
        const long n = written.load(), tot = rep.total - already;
        const double rate = n / std::max(el, 1e-9);
        const double eta = (tot - n) / std::max(rate, 1e-9);
        const int width = 30, fill = static_cast<int>(width * static_cast<double>(n) / std::max(tot, 1L));
        if (tty)
          std::fprintf(stderr, "\r[%.*s%*s] %ld/%ld sims, %ld failed, %.1f sims/s, ETA %s   ", fill,
                       "##############################", width - fill, "", n + already, rep.total, failed.load() , rate, fmt_time(eta).c_str());
        else
          std::fprintf(stderr, "ftcmc campaign: %ld/%ld sims, %ld failed, %.1f sims/s, ETA %s\n", n + already, rep.total,
                       failed.load(), rate, fmt_time(eta).c_str());
        std::fflush(stderr);
      }
    }
    journal.sync();
  });

  // The workers: dynamic schedule over runs; each run flies every missing variant on the same draw.
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long i = 0; i < static_cast<long>(pending.size()); ++i) {
    if (g_stop.load()) continue;
    const long k = pending[static_cast<std::size_t>(i)];
    for (long v = 0; v < V; ++v) {
      if (done.count({static_cast<std::uint32_t>(k), static_cast<std::uint32_t>(v)})) continue;
      if (g_stop.load()) break;
      // The history is kept only if retained; failures are known only afterwards, so record it when
      // failures are retained and drop it from passing runs.
      const bool may_keep = c.output.retention.all || c.output.retention.failures || k < c.output.retention.first ||
                            (c.output.retention.every > 0 && k % c.output.retention.every == 0);
      RunRecord r = simulate_run(c, sampler, static_cast<std::uint64_t>(k), static_cast<std::uint32_t>(v), cache, may_keep);
      if (!c.output.retention.keep(k, r.status != 0)) {
        r.samples = 0;
        r.history.clear();
      }
      queue.push(std::move(r));
    }
  }
  queue.close();
  writer.join();
  sigaction(SIGINT, &old_int, nullptr);
  sigaction(SIGTERM, &old_term, nullptr);
  if (!o.quiet && ::isatty(2)) std::fprintf(stderr, "\n");

  rep.simulations_done = written.load();
  rep.failures = failed.load();
  rep.interrupted = g_stop.load();
  rep.complete = already + rep.simulations_done >= rep.total;
  // Assemble the HDF5 file (also, partial, after an interrupt, so the completed runs can be read).
  io::assemble_campaign(o.out, jpath, c, prov, rep.complete);
  if (rep.complete) fs::remove(jpath);
  rep.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return rep;
}

}  // namespace ftcmc::campaign
