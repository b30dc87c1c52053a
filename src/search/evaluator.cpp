#include "search/evaluator.h"

#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

#include "campaign/campaign_file.h"
#include "run/lockstep.h"
#include "run/parallel_error.h"
#include "run/runner.h"
#include "io/ini.h"
#include "control/controller.h"
#include "io/paths.h"
#include "sim/metric_schema.h"
#include "util/error.h"

namespace ftcmc::search {

campaign::CampaignSpec search_campaign(const campaign::CampaignSpec& base, const std::string& variant, const std::string& search,
                                       const std::vector<std::pair<std::string, std::string>>& options, long budget,
                                       model::SourceCache* cache) {
  // Any registered law: the search flies the campaign's box, whichever laws its file compares.
  if (!control::controller_registry().find(variant)) {
    std::string names;
    for (const auto& law : control::controller_registry().all()) names += (names.empty() ? "" : ", ") + law.name;
    throw InputError(base.path, 0, "--variant", "'" + escaped_excerpt(variant) + "' is not a registered control law (" + names + ")");
  }
  if (base.dispersions.empty()) throw InputError(base.path, 0, "dispersions", "the campaign disperses no key: there is nothing to search");
  io::IniDoc doc = io::IniDoc::parse_string(base.effective_text, base.path);
  doc.set("campaign.design", "points", "ftcmc " + search);
  doc.set("campaign.search", search, "ftcmc " + search);
  doc.set("campaign.variants", variant, "--variant");
  doc.set("campaign.runs", std::to_string(budget), "ftcmc " + search);
  for (const auto& [k, v] : options) {
    doc.set("search." + k, v, "ftcmc " + search);
    // The search's seed is also the noise seed: evaluation i's noise and gusts come from (seed, i).
    if (k == "seed") doc.set("campaign.seed", v, "--seed");
  }
  campaign::CampaignSpec c = campaign::read_campaign(doc, io::parent_dir(base.path), cache, /*search_file=*/true);
  c.text = base.text;
  return c;
}

std::vector<BoxDimension> search_box(const campaign::CampaignSpec& c) {
  using K = campaign::Distribution::Kind;
  std::vector<BoxDimension> box;
  for (const auto& d : c.dispersions) {
    BoxDimension b;
    b.key = d.key;
    b.lower = 0;
    b.upper = kUnitTop;
    switch (d.dist.kind) {
      case K::Choice:
        b.categorical = true;
        b.categories = static_cast<int>(d.dist.choices.size());
        break;
      case K::Normal:  // unbounded: its 1e-6 .. 1 - 1e-6 quantiles (+-4.75 sigma)
        b.lower = 1e-6;
        b.upper = 1 - 1e-6;
        break;
      case K::Const:
        b.fixed = true;
        b.lower = b.upper = 0.5;
        break;
      default:
        break;
    }
    box.push_back(b);
  }
  return box;
}

int margin_index(const std::string& name) {
  const int i = sim::metric_index(name);
  if ((name != "safety_margin" && name.rfind("margin_", 0) != 0) || i < 0)
    throw InputError("", 0, "--margin", "'" + escaped_excerpt(name) + "' is not a margin (" + sim::margin_names() + ")");
  return i;
}

Evaluator::Evaluator(const campaign::CampaignSpec& c, const EvaluatorOptions& o) : c_(c), o_(o), session_(c, o.session) {
  budget_ = static_cast<std::uint64_t>(o.session.range.end);
  written_.assign(static_cast<std::size_t>(budget_), false);
  if (session_.resuming()) {
    campaign::JournalStream js(session_.journal_path(), session_.header());
    std::vector<campaign::RunRecord> block;
    while (js.next(1024, block))
      for (auto& r : block) {
        written_[r.run] = true;
        r.chunks.clear();  // a reused evaluation needs its margin and point, not its history again
        journaled_[r.run] = std::move(r);  // the session checked the journal's run range
      }
  }
}

Evaluator::~Evaluator() = default;

std::vector<campaign::RunRecord> Evaluator::fly(std::uint64_t first_id, const std::vector<std::vector<double>>& u) {
  const std::size_t n = u.size(), d = c_.dispersions.size(), extra = c_.extra_columns.size();
  if (first_id + n > budget_) throw std::logic_error("search: evaluation beyond the budget");
  std::vector<campaign::RunRecord> out(n);
  std::vector<std::size_t> todo;
  for (std::size_t i = 0; i < n; ++i) {
    const auto j = journaled_.find(first_id + i);
    if (j != journaled_.end()) {
      // The journal's evaluation of this id must be this point: a search is deterministic, so a
      // difference means the journal is another search's (the hash check makes that unlikely).
      for (std::size_t k = 0; k < d; ++k)
        if (j->second.extra.size() != extra || j->second.extra[k] != u[i][k])
          throw InputError(o_.session.out, 0, "--resume", "the journal's evaluation " + std::to_string(first_id + i) +
                                                                " is another point than this search asks for: start again with --force");
      out[i] = std::move(j->second);
      journaled_.erase(j);
      ++reused_;
    } else {
      todo.push_back(i);
    }
  }
  const int threads = campaign::worker_threads(o_.threads);
  const auto& ret = c_.output.retention;
  auto request = [&](std::size_t i) {
    const std::uint64_t id = first_id + i;
    campaign::RunRequest req{id, 0};
    req.keep_history = ret.may_keep(static_cast<long>(id));
    req.retain = [&ret, id](std::int32_t st) { return ret.keep(static_cast<long>(id), sim::is_failure(static_cast<sim::RunStatus>(st))); };
    return req;
  };
  auto store = [&](std::size_t i, campaign::RunRecord&& r) {
    out[i] = std::move(r);
    out[i].extra.assign(extra, 0.0);
    for (std::size_t k = 0; k < d; ++k) out[i].extra[k] = u[i][k];
  };
  // What a worker throws (bad_alloc; a point's own failures are its record) is rethrown after the
  // region.
  campaign::ParallelError error;
  if (model::simd_width(o_.simd) > 1 && todo.size() >= static_cast<std::size_t>(threads * model::simd_width(o_.simd) / 2)) {
    // A batch of points (a start design, a level's chains) in lockstep lanes, the same records,
    // once it can fill half the threads' lanes (a thread takes W points at once).
    std::atomic<std::size_t> cursor{0};
#pragma omp parallel num_threads(threads)
    error.guard([&] {
      campaign::fly_lockstep(
          c_, o_.simd,
          [&](campaign::LockstepJob& job) {
            if (error.any()) return false;
            const std::size_t t = cursor.fetch_add(1);
            if (t >= todo.size()) return false;
            job.req = request(todo[t]);
            job.u = u[todo[t]];
            return true;
          },
          [&](campaign::RunRecord&& r) { store(static_cast<std::size_t>(r.run - first_id), std::move(r)); });
    });
  } else {
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
    for (std::size_t t = 0; t < todo.size(); ++t) {
      if (error.any()) continue;
      error.guard([&] { store(todo[t], campaign::simulate_point(c_, u[todo[t]], request(todo[t]))); });
    }
  }
  error.rethrow();
  flown_ += static_cast<long>(todo.size());
  return out;
}

EvaluatorOptions evaluator_options(const SearchCommon& o, const char* tool, long budget, int margin) {
  EvaluatorOptions eo;
  eo.session.out = o.out;
  eo.session.command = o.command;
  eo.session.range = {0, budget};
  eo.session.resume = o.resume;
  eo.session.force = o.force;
  eo.session.quiet = o.quiet;
  eo.session.tool = tool;
  eo.threads = o.threads;
  if (o.simd >= 0) eo.simd = static_cast<model::SimdIsa>(o.simd);
  eo.session.simd = std::string(model::simd_isa_name(eo.simd)) + ", " + std::to_string(model::simd_width(eo.simd)) + (model::simd_width(eo.simd) == 1 ? " lane" : " lanes");
  eo.margin = margin;
  return eo;
}

double Evaluator::margin(const campaign::RunRecord& r) const {
  if (r.status == static_cast<std::int32_t>(sim::RunStatus::InvalidInput)) return std::numeric_limits<double>::quiet_NaN();
  return r.metrics[static_cast<std::size_t>(o_.margin)];
}

void Evaluator::record(const std::vector<campaign::RunRecord>& rs) {
  bool any = false;
  for (const auto& r : rs) {
    if (written_[r.run]) continue;
    session_.journal().append(r);
    written_[r.run] = true;
    any = true;
  }
  if (any) session_.journal().sync();
}

campaign::AssemblyReport Evaluator::finish(long n, const std::function<void(io::H5Writer&)>& add) {
  session_.close_journal();
  campaign::RunRange rows{0, n};
  return session_.assemble(rows, add);
}

}  // namespace ftcmc::search
