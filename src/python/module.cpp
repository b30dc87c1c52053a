// The extension module behind `import ftcmc` (src/python/ftcmc): the simulator, a campaign's box
// and its evaluation on the worker threads, and control laws written in Python. The package's
// Python code turns what this returns into xarray and pandas objects; this file only moves numbers
// and names across, with the GIL released wherever the plant flies.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <shared_mutex>
#include <string>
#include <utility>
#include <vector>

#include "campaign/campaign_file.h"
#include "campaign/model.h"
#include "campaign/validity.h"
#include "cli/commands.h"
#include "cli/options.h"
#include "control/airspeed_hold.h"
#include "control/controller.h"
#include "control/fmu_law.h"
#include "control/settings.h"
#include "io/paths.h"
#include "run/lockstep.h"
#include "run/runner.h"
#include "run/session.h"
#include "search/evaluator.h"
#include "sim/closed_loop.h"
#include "sim/metric_schema.h"
#include "sim/scenario_file.h"
#include "util/error.h"
#include "version.h"

namespace py = pybind11;
using namespace ftcmc;

namespace {

using Sets = std::vector<std::pair<std::string, std::string>>;

[[noreturn]] void raise_keyboard_interrupt() {
  PyErr_SetNone(PyExc_KeyboardInterrupt);
  throw py::error_already_set();
}

// Registering a law changes the process's registry, which every reading of a file and every run
// reads: the flights and readings share this lock, register_law takes it alone. Each is taken with
// the GIL released, so that no thread waits for it while holding the GIL a Python law's step needs.
std::shared_mutex g_registry_lock;
// Counts the Python laws registered again: a Campaign read before reads its file again, so that
// its runs fly the law as it is now.
std::atomic<long> g_law_generation{0};
// One Ctrl-C handler at a time (run/session.h's StopSignals is the process's).
std::mutex g_stop_lock;
using Shared = std::shared_lock<std::shared_mutex>;
template <class Lock, class M>
Lock lock_without_gil(M& m) {
  py::gil_scoped_release unlocked;
  return Lock(m);
}

// Set when a Python law's step raised KeyboardInterrupt (Ctrl-C while it held the GIL): the run
// ends there, and the call that flew it raises KeyboardInterrupt. Cleared as each flying call begins.
std::atomic<bool> g_law_interrupted{false};

// True on a thread while it runs a Python law's __init__ or step: ftcmc is not called from there
// (it would wait for itself: the flight holds the locks the call needs).
thread_local bool t_in_law = false;

struct InLaw {
  InLaw() { t_in_law = true; }
  ~InLaw() { t_in_law = false; }
  InLaw(const InLaw&) = delete;
  InLaw& operator=(const InLaw&) = delete;
};

// What every call into ftcmc checks first.
void entering(const char* what) {
  if (t_in_law)
    throw InputError("", 0, what, "ftcmc is called from inside a Python law's __init__ or step: a law may not fly or read "
                                  "campaigns; do that before or after the flight");
}

// The GIL for a Python law on any thread. On a thread Python did not make (an OpenMP worker), the
// first acquisition makes its thread state and keeps it for the thread's life, rather than making
// and freeing one at every step.
struct LawGil {
  LawGil() {
    thread_local bool kept = false;
    if (!kept) {
      gil.inc_ref();
      kept = true;
    }
  }
  py::gil_scoped_acquire gil;
};

// A std::vector handed to numpy without a copy: the array owns it through a capsule.
py::array_t<double> as_array(std::vector<double>&& v) {
  auto* p = new std::vector<double>(std::move(v));
  py::capsule owner(p, [](void* q) { delete static_cast<std::vector<double>*>(q); });
  return py::array_t<double>({static_cast<py::ssize_t>(p->size())}, {sizeof(double)}, p->data(), owner);
}

py::list metric_schema() {
  py::list l;
  for (const auto& m : sim::metric_fields()) l.append(py::make_tuple(m.name, m.units, m.long_name));
  return l;
}

py::list status_names() {
  py::list l;
  for (int i = 0; i < sim::kRunStatusCount; ++i) l.append(sim::status_name(static_cast<sim::RunStatus>(i)));
  return l;
}

py::list signal_table(const std::vector<control::FmuSignal>& t) {
  py::list l;
  for (const auto& s : t) l.append(py::make_tuple(s.name, s.units, s.meaning));
  return l;
}

// ---- one scenario ---------------------------------------------------------------------------------

// A flown run as the package's Run reads it: status, metrics, and the history handed over without a copy.
py::dict result_dict(sim::ClosedLoopResult& r, const std::array<double, sim::kMetricCount>& values) {
  py::dict out;
  out["status"] = sim::status_name(r.status);
  out["reason"] = r.reason;
  out["t_end"] = r.t_end_s;
  out["t_fail"] = r.t_fail_s;
  out["finite"] = r.finite;
  py::dict metrics;
  for (std::size_t i = 0; i < values.size(); ++i) metrics[sim::kMetrics[i].name] = values[i];
  out["metrics"] = metrics;
  py::list channels, columns;
  const auto& chans = r.series.channels();
  std::vector<std::vector<double>> cols = r.series.release_columns();
  for (std::size_t i = 0; i < chans.size(); ++i) {
    channels.append(py::make_tuple(chans[i].name, chans[i].units, chans[i].long_name));
    columns.append(as_array(std::move(cols[i])));
  }
  out["channels"] = channels;
  out["columns"] = columns;
  return out;
}

py::dict simulate(const std::string& scenario, const Sets& sets, bool history) {
  entering("simulate");
  const auto shared = lock_without_gil<Shared>(g_registry_lock);
  const sim::LoadedScenario ls = sim::load_scenario(scenario, sets);
  const sim::Scenario& sc = ls.scenario;
  py::list warnings;
  for (const auto& line : campaign::scenario_validity(sc)) warnings.append(line);
  sim::RunOptions opt;
  opt.log = history;
  sim::ClosedLoopResult r;
  g_law_interrupted = false;
  {
    py::gil_scoped_release unlocked;  // a Python law takes it back inside its step only
    try {
      sim::simulate_closed_loop(sc, opt, r);
    } catch (const control::LawFailure& e) {  // the law could not be built: the run's result, as in a campaign
      r = sim::ClosedLoopResult{};
      r.status = sim::RunStatus::SolverFailure;
      r.reason = e.what();
      r.t_fail_s = 0;
      r.finite = true;
    }
  }
  if (g_law_interrupted.exchange(false)) raise_keyboard_interrupt();
  auto values = sim::metric_values(r);
  if (r.status == sim::RunStatus::SolverFailure && r.series.size() == 0 && r.t_end_s == 0)
    values.fill(std::numeric_limits<double>::quiet_NaN());  // nothing was flown
  py::dict out = result_dict(r, values);
  out["scenario"] = ls.path;
  out["scenario_text"] = ls.text;
  out["variant"] = sc.controller.variant;
  out["warnings"] = warnings;
  py::dict prov;
  for (const auto& [k, v] : sim::law_provenance(sc)) prov[py::str(k)] = v;
  out["provenance"] = prov;
  return out;
}

// ---- a campaign's box, evaluated ------------------------------------------------------------------

const char* kind_name(campaign::Distribution::Kind k) {
  using K = campaign::Distribution::Kind;
  switch (k) {
    case K::Uniform: return "uniform";
    case K::Normal: return "normal";
    case K::TruncNormal: return "truncnormal";
    case K::LogUniform: return "loguniform";
    case K::Choice: return "choice";
    case K::Const: return "const";
  }
  return "";
}

class Campaign {
 public:
  Campaign(const std::string& name_or_path, const Sets& sets) : name_(name_or_path), sets_(sets) {
    entering("Campaign");
    const auto shared = lock_without_gil<Shared>(g_registry_lock);
    load();
  }

  const campaign::CampaignSpec& spec() const { return spec_; }

  py::list dispersions() const {
    py::list l;
    for (std::size_t j = 0; j < spec_.dispersions.size(); ++j) {
      const auto& d = spec_.dispersions[j];
      py::dict x;
      x["key"] = d.key;
      x["text"] = d.dist.text;
      x["kind"] = kind_name(d.dist.kind);
      x["params"] = d.dist.p;
      x["choices"] = d.dist.choices;
      py::list w;
      for (std::size_t i = 0; i < d.dist.choices.size(); ++i) w.append(d.dist.choice_probability(i));
      x["weights"] = w;
      x["numeric"] = d.dist.numeric_choices;
      x["units"] = sim::scenario_key_units(d.key).value_or("1");
      x["origin"] = d.origin;
      x["line"] = d.line;
      const auto [m, wi] = j < spec_.active_under.size() ? spec_.active_under[j] : std::pair<int, int>{-1, -1};
      x["active_under"] = m < 0 ? py::object(py::none()) : py::object(py::make_tuple(spec_.dispersions[static_cast<std::size_t>(m)].key, wi));
      l.append(x);
    }
    return l;
  }

  /// Design coordinates of values (n x d): each column through its distribution's inverse.
  py::array_t<double> coordinates(const py::array_t<double, py::array::c_style>& values) const {
    const auto [n, d] = shape_of(values);
    py::array_t<double> u({n, d});
    auto in = values.unchecked<2>();
    auto out = u.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i) {
      for (py::ssize_t k = 0; k < d; ++k) {
        const auto& disp = spec_.dispersions[static_cast<std::size_t>(k)];
        if (std::isnan(in(i, k)) && gate(k).first >= 0) continue;  // a parameter of a fault mode: below
        try {
          out(i, k) = disp.dist.coordinate(in(i, k));
        } catch (const std::invalid_argument& e) {
          throw InputError(disp.origin, disp.line, disp.key, "point " + std::to_string(i) + ": " + e.what());
        }
      }
      // NaN, as /runs stores a parameter of a fault mode the run did not draw: any coordinate flies
      // the same run then, and a NaN of a mode that is drawn is refused.
      for (py::ssize_t k = 0; k < d; ++k) {
        const auto [m, w] = gate(k);
        if (!std::isnan(in(i, k)) || m < 0) continue;
        const auto& mode = spec_.dispersions[static_cast<std::size_t>(m)];
        if (static_cast<int>(mode.dist.choice_index(out(i, m))) == w) {
          const auto& disp = spec_.dispersions[static_cast<std::size_t>(k)];
          throw InputError(disp.origin, disp.line, disp.key, "point " + std::to_string(i) + ": NaN, but " + mode.key +
                                                                 " draws the mode it acts under: give a value");
        }
        out(i, k) = 0.5;
      }
    }
    return u;
  }

  /// Values of design coordinates (n x d).
  py::array_t<double> values(const py::array_t<double, py::array::c_style>& u) const {
    const auto [n, d] = shape_of(u);
    check_unit(u, "u");
    py::array_t<double> v({n, d});
    auto in = u.unchecked<2>();
    auto out = v.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i)
      for (py::ssize_t k = 0; k < d; ++k) out(i, k) = spec_.dispersions[static_cast<std::size_t>(k)].dist.value(in(i, k));
    return v;
  }

  /// Design coordinates of standard-normal points, u = Phi(z), as `ftcmc rare` maps them.
  py::array_t<double> from_normal(const py::array_t<double, py::array::c_style>& z) const {
    const auto [n, d] = shape_of(z);
    py::array_t<double> u({n, d});
    auto in = z.unchecked<2>();
    auto out = u.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < n; ++i)
      for (py::ssize_t k = 0; k < d; ++k) {
        const auto& disp = spec_.dispersions[static_cast<std::size_t>(k)];
        if (!std::isfinite(in(i, k))) throw InputError(disp.origin, disp.line, disp.key, "point " + std::to_string(i) + ": a normal coordinate must be finite");
        out(i, k) = std::clamp(campaign::normal_cdf(in(i, k)), std::numeric_limits<double>::min(), search::kUnitTop);
      }
    return u;
  }

  /// The campaign's own design points of runs [first, first + n).
  py::array_t<double> design(long first, long n) const {
    if (first < 0 || n < 0 || first + n > spec_.runs)
      throw InputError(spec_.path, 0, "campaign.runs", "runs " + std::to_string(first) + ".." + std::to_string(first + n - 1) + " are not in 0.." + std::to_string(spec_.runs - 1));
    const campaign::DesignSampler s = campaign::campaign_sampler(spec_);
    const auto d = static_cast<py::ssize_t>(spec_.dispersions.size());
    py::array_t<double> u({static_cast<py::ssize_t>(n), d});
    auto out = u.mutable_unchecked<2>();
    for (long i = 0; i < n; ++i) {
      const std::vector<double> p = s.point(static_cast<std::uint64_t>(first + i));
      for (py::ssize_t k = 0; k < d; ++k) out(i, k) = p[static_cast<std::size_t>(k)];
    }
    return u;
  }

  /// Run `run` of the campaign for `variant` as the campaign flew it (its design point, its noise),
  /// with its history at the control rate: what `ftcmc replay` flies.
  py::dict replay(long run, const std::string& variant) {
    entering("replay");
    const auto shared = lock_without_gil<Shared>(g_registry_lock);
    refresh();
    if (run < 0 || run >= spec_.runs) throw InputError(spec_.path, 0, "run", "run " + std::to_string(run) + " is not in 0.." + std::to_string(spec_.runs - 1));
    const auto it = std::find(spec_.variants.begin(), spec_.variants.end(), variant);
    if (it == spec_.variants.end()) throw InputError(spec_.path, 0, "campaign.variants", "the campaign does not fly '" + variant + "'");
    campaign::RunRequest req(static_cast<std::uint64_t>(run), static_cast<std::uint32_t>(it - spec_.variants.begin()));
    req.keep_history = true;
    req.full_rate = true;
    sim::ClosedLoopResult r;
    req.full = &r;
    campaign::RunRecord rec;
    g_law_interrupted = false;
    {
      py::gil_scoped_release unlocked;
      rec = campaign::simulate_run(spec_, campaign::campaign_sampler(spec_), req);
    }
    if (g_law_interrupted.exchange(false)) raise_keyboard_interrupt();
    py::dict out = result_dict(r, rec.metrics);
    out["status"] = sim::status_name(static_cast<sim::RunStatus>(rec.status));
    out["reason"] = rec.reason;
    out["t_fail"] = rec.t_fail;
    return out;
  }

  /// Flies the points u (n x d, design coordinates) for `variant` on the threads, the GIL released.
  /// Point i flies the noise and gusts of streams[i] (with the campaign's seed). Returns the metrics (n x metric count), the status codes and the reasons.
  py::tuple evaluate(const py::array_t<double, py::array::c_style>& u, const std::string& variant,
                     const py::array_t<std::int64_t, py::array::c_style>& streams, int threads) {
    entering("evaluate");
    const auto [n, d] = shape_of(u);
    check_unit(u, "u");
    if (streams.ndim() != 1 || streams.shape(0) != n) throw InputError("", 0, "noise", "give one noise stream per point");
    const std::int64_t* K = streams.data();
    for (py::ssize_t i = 0; i < n; ++i)
      if (K[i] < 0 || K[i] > std::numeric_limits<std::uint32_t>::max())  // a record's run field
        throw InputError("", 0, "noise", "point " + std::to_string(i) + ": stream " + std::to_string(K[i]) + " is not in 0 .. 2^32 - 1");
    const auto shared = lock_without_gil<Shared>(g_registry_lock);
    refresh();
    const campaign::CampaignSpec& pc = points_campaign(variant);
    const auto nm = static_cast<py::ssize_t>(sim::kMetricCount);
    py::array_t<double> metrics({n, nm});
    py::array_t<std::int32_t> status(n);
    std::vector<std::string> reasons(static_cast<std::size_t>(n));
    double* M = metrics.mutable_data();
    std::int32_t* S = status.mutable_data();
    const double* U = u.data();
    bool stopped = false;
    std::exception_ptr error;
    g_law_interrupted = false;
    {
      py::gil_scoped_release unlocked;
      const std::lock_guard<std::mutex> one(g_stop_lock);
      campaign::StopSignals signals;  // Ctrl-C: the runs in hand finish, then KeyboardInterrupt
      std::mutex m;
      const int nt = campaign::worker_threads(threads);
      auto put = [&](py::ssize_t i, const campaign::RunRecord& rec) {
        for (py::ssize_t k = 0; k < nm; ++k) M[i * nm + k] = rec.metrics[static_cast<std::size_t>(k)];
        S[i] = rec.status;
        reasons[static_cast<std::size_t>(i)] = rec.reason;
      };
      auto keep_error = [&] {
        const std::lock_guard<std::mutex> l(m);
        if (!error) error = std::current_exception();
        campaign::request_stop();
      };
      const model::SimdIsa isa = model::best_simd_isa();
      // In SIMD lockstep, as a campaign flies (the same records as one point at a time), once the
      // points can fill half the threads' lanes: a thread takes W points at once, so a few points
      // would leave the other threads idle.
      if (model::simd_width(isa) > 1 && n >= static_cast<py::ssize_t>(nt) * model::simd_width(isa) / 2) {
        std::atomic<py::ssize_t> cursor{0};
#pragma omp parallel num_threads(nt)
        try {
          campaign::fly_lockstep(
              pc, isa,
              [&](campaign::LockstepJob& job) {
                if (campaign::stop_requested()) return false;
                const py::ssize_t i = cursor.fetch_add(1);
                if (i >= n) return false;
                job.req = campaign::RunRequest(static_cast<std::uint64_t>(K[i]), 0);
                job.u.assign(U + i * d, U + (i + 1) * d);
                job.tag = static_cast<std::size_t>(i);
                return true;
              },
              [&](campaign::RunRecord&& rec, std::size_t i) { put(static_cast<py::ssize_t>(i), rec); });
        } catch (...) {
          keep_error();
        }
      } else {
#pragma omp parallel for schedule(dynamic, 1) num_threads(nt)
        for (py::ssize_t i = 0; i < n; ++i) {
          if (campaign::stop_requested()) continue;
          try {
            const std::vector<double> ui(U + i * d, U + (i + 1) * d);
            put(i, campaign::simulate_point(pc, ui, campaign::RunRequest(static_cast<std::uint64_t>(K[i]), 0)));
          } catch (...) {
            keep_error();
          }
        }
      }
      const bool law_interrupted = g_law_interrupted.exchange(false);
      stopped = campaign::stop_requested() || law_interrupted;
    }
    if (error) std::rethrow_exception(error);
    if (stopped) raise_keyboard_interrupt();
    return py::make_tuple(metrics, status, reasons);
  }

 private:
  std::pair<int, int> gate(py::ssize_t k) const {
    const auto j = static_cast<std::size_t>(k);
    return j < spec_.active_under.size() ? spec_.active_under[j] : std::pair<int, int>{-1, -1};
  }
  static std::pair<py::ssize_t, py::ssize_t> shape_of_any(const py::array& a) {
    if (a.ndim() != 2) throw InputError("", 0, "points", "points must be a 2-D array (points x keys), not " + std::to_string(a.ndim()) + "-D");
    return {a.shape(0), a.shape(1)};
  }
  std::pair<py::ssize_t, py::ssize_t> shape_of(const py::array& a) const {
    const auto s = shape_of_any(a);
    if (static_cast<std::size_t>(s.second) != spec_.dispersions.size())
      throw InputError(spec_.path, 0, "points", "points have " + std::to_string(s.second) + " columns, but the campaign disperses " +
                                                    std::to_string(spec_.dispersions.size()) + " keys");
    return s;
  }
  void check_unit(const py::array_t<double, py::array::c_style>& u, const char* what) const {
    auto a = u.unchecked<2>();
    for (py::ssize_t i = 0; i < a.shape(0); ++i)
      for (py::ssize_t k = 0; k < a.shape(1); ++k)
        if (!(a(i, k) >= 0 && a(i, k) < 1)) {
          const auto& disp = spec_.dispersions[static_cast<std::size_t>(k)];
          char b[64];
          std::snprintf(b, sizeof b, "%.17g", a(i, k));
          throw InputError(disp.origin, disp.line, disp.key, std::string("point ") + std::to_string(i) + ": the design coordinate " + what + " = " + b +
                                                                 " is outside [0, 1)");
        }
  }
  // The campaign as a points design for one law (a search's campaign, as falsify and rare fly it):
  // evaluation i's noise is that of stream i, with the campaign's seed.
  const campaign::CampaignSpec& points_campaign(const std::string& variant) {
    auto it = points_.find(variant);
    if (it != points_.end()) return *it->second;
    auto pc = std::make_unique<campaign::CampaignSpec>(search::search_campaign(spec_, variant, "falsify", {}, campaign::kMaxRuns, &cache_));
    return *points_.emplace(variant, std::move(pc)).first->second;
  }

  void load() {
    campaign::CampaignOverrides ov;
    ov.sets = sets_;
    generation_ = g_law_generation.load();
    spec_ = campaign::load_campaign(name_, ov, &cache_);
    points_.clear();
  }
  // A Python law registered again since the file was read: read it again (its laws' factories hold
  // the classes as they were).
  void refresh() {
    if (generation_ != g_law_generation.load()) load();
  }

  std::string name_;
  Sets sets_;
  long generation_ = 0;
  model::SourceCache cache_;
  campaign::CampaignSpec spec_;
  std::map<std::string, std::unique_ptr<campaign::CampaignSpec>> points_;
};

// ---- a campaign run to its file -------------------------------------------------------------------

int run_campaign(const std::vector<std::string>& args) {
  entering("run_campaign");
  int rc = 0;
  g_law_interrupted = false;
  {
    py::gil_scoped_release unlocked;
    const Shared shared(g_registry_lock);
    const std::lock_guard<std::mutex> one(g_stop_lock);
    rc = cli::cmd_campaign(args);
  }
  const bool law_interrupted = g_law_interrupted.exchange(false);
  if (rc == cli::kExitInterrupted || law_interrupted) raise_keyboard_interrupt();
  return rc;
}

// ---- laws written in Python -----------------------------------------------------------------------

// A Python object kept by C++ objects that may die on any thread: its reference is dropped with
// the GIL held, and not at all once the interpreter is gone.
struct PyRef {
  explicit PyRef(py::object o) : obj(std::move(o)) {}
  ~PyRef() {
    if (!Py_IsInitialized()) {
      (void)obj.release();
      return;
    }
    py::gil_scoped_acquire gil;
    obj = py::object();
  }
  PyRef(const PyRef&) = delete;
  PyRef& operator=(const PyRef&) = delete;
  py::object obj;
};

struct PyLawDef {
  std::string name;
  std::shared_ptr<PyRef> cls;
  std::vector<std::pair<std::string, double>> settings;  // name, default
  std::string origin;                                    // module.qualname and the source's hash, for provenance
};

std::mutex g_laws_mutex;
std::map<std::string, PyLawDef>& py_laws() {
  static auto* m = new std::map<std::string, PyLawDef>;  // never destroyed: read by factories until exit
  return *m;
}

constexpr int kLawInputs = 17;  // t, dt and the 15 signals of control::fmu_inputs() (checked at import)

// Runs of Python laws take turns, one at a time in the process, each holding its turn for its whole
// flight: two workers that each take the GIL at every control step hand it back and forth, and
// that costs more than the steps (measured: 84 ms per simulation on 2 threads against 29 ms on 1,
// bench/README.md). Runs of C++ laws fly beside them on the other workers.
std::mutex& python_law_turn() {
  static std::mutex m;
  return m;
}

class PythonLaw final : public control::Controller {
 public:
  PythonLaw(const PyLawDef& def, const std::vector<std::pair<std::string, double>>& values, const control::ControllerContext& ctx,
            const control::AirspeedHoldGains& hold)
      : turn_(python_law_turn()), name_(def.name), cls_(def.cls), hold_(hold, ctx.Va_trim, ctx.trim->controls.delta_t) {
    const std::vector<double> cv = control::context_parameter_values(ctx);
    const LawGil gil;
    try {
      py::dict context;
      const auto& names = control::fmu_context_parameters();
      for (std::size_t i = 0; i < names.size(); ++i) {
        std::string k = names[i].name;
        context[py::str(k.substr(6))] = cv[i];  // without "ftcmc_"
      }
      py::array_t<double> G({3, 3});
      for (int i = 0; i < 9; ++i) G.mutable_data()[i] = cv[10 + static_cast<std::size_t>(i)];
      context["G"] = G;
      py::dict settings;
      for (const auto& [k, v] : values) settings[py::str(k)] = v;
      {
        const InLaw in_law;
        obj_ = cls_->obj(context, settings);
      }
      step_ = obj_.attr("step");
      py::array_t<double> in(kLawInputs);
      in_data_ = in.mutable_data();
      in_ = std::move(in);
    } catch (py::error_already_set& e) {
      if (e.matches(PyExc_KeyboardInterrupt)) {
        g_law_interrupted = true;
        campaign::request_stop();
      }
      obj_ = step_ = py::object();
      throw control::LawFailure("Python law '" + name_ + "': constructing it raised " + e.what());
    }
  }
  ~PythonLaw() override {
    if (!Py_IsInitialized()) {
      (void)obj_.release(), (void)step_.release(), (void)in_.release();
      return;
    }
    const LawGil gil;
    obj_ = step_ = in_ = py::object();
  }

  control::ControllerOutput step(const control::ControllerInput& in) override {
    control::ControllerOutput out;
    const LawGil gil;
    double* v = in_data_;
    v[0] = in.t_s;
    v[1] = in.dt_s;
    for (int i = 0; i < 3; ++i) {
      v[2 + i] = in.meas->omega_m[i];
      v[5 + i] = in.meas->Phi_m[i];
      v[11 + i] = in.ref->Phi_d[i];
      v[14 + i] = in.ref->Phi_dot_d[i];
    }
    v[8] = in.meas->Va_m;
    v[9] = in.meas->alpha_m;
    v[10] = in.meas->beta_m;
    py::ssize_t n = 0;
    const double* y = nullptr;
    py::object keep;  // the returned array, alive while y points into it
    try {
      py::object r;
      {
        const InLaw in_law;
        r = step_(in_);
      }
      auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(r);
      if (!a || a.ndim() != 1) {
        PyErr_Clear();
        throw control::LawFailure(at(in.t_s) + "step returned " + std::string(py::str(py::type::of(r).attr("__name__"))) +
                                  ", not a 1-D array of 3, 4 or 13 numbers (ftcmc.OUTPUTS)");
      }
      n = a.shape(0);
      y = a.data();
      keep = std::move(a);
    } catch (py::error_already_set& e) {
      if (e.matches(PyExc_KeyboardInterrupt)) {
        g_law_interrupted = true;
        campaign::request_stop();
      }
      throw control::LawFailure(at(in.t_s) + "step raised " + e.what());
    }
    if (n != 3 && n != 4 && n != 13) throw control::LawFailure(at(in.t_s) + "step returned " + std::to_string(n) + " numbers, not 3, 4 or 13 (ftcmc.OUTPUTS)");
    for (int i = 0; i < 3; ++i) out.surface_cmd_rad[i] = y[i];
    out.throttle_cmd = n >= 4 ? y[3] : hold_.step(in.meas->Va_m, in.dt_s);
    if (n == 13)
      for (int i = 0; i < 3; ++i) {
        out.surface_unsat_rad[i] = y[4 + i];
        out.actuator_fault_est_rad[i] = y[7 + i];
        out.gyro_fault_est_rad_s[i] = y[10 + i];
      }
    return out;
  }

 private:
  std::string at(double t) const {
    char b[64];
    std::snprintf(b, sizeof b, " at t = %.6g s: ", t);
    return "Python law '" + name_ + "'" + b;
  }
  std::unique_lock<std::mutex> turn_;  // first: released last, after the Python objects
  std::string name_;
  std::shared_ptr<PyRef> cls_;
  // Python objects only, so that none is made before the constructor holds the GIL.
  py::object obj_, step_, in_;
  double* in_data_ = nullptr;
  control::AirspeedHold hold_;
};

control::ControllerInfo python_law_info(const PyLawDef& def, const std::map<std::string, std::string>& units, const std::string& summary,
                                        bool fault_estimates, bool gyro_estimates) {
  control::ControllerInfo info;
  info.name = def.name;
  info.section = def.name;
  info.summary = summary.empty() ? "a control law in Python (" + def.origin + ")" : summary;
  info.fault_estimates = fault_estimates;
  info.gyro_estimates = gyro_estimates;
  for (const auto& [k, d] : def.settings) {
    (void)d;
    const auto u = units.find(k);
    info.key_units.emplace_back(def.name + "." + k, u == units.end() ? "1" : u->second);
  }
  const std::string name = def.name;
  info.configure = [name](io::IniReader& r, const control::LawEnvironment&) -> control::LawSetup {
    PyLawDef d;
    {
      const std::lock_guard<std::mutex> l(g_laws_mutex);
      d = py_laws().at(name);
    }
    std::vector<std::pair<std::string, double>> values;
    for (const auto& [k, dflt] : d.settings) values.emplace_back(k, r.number_or(name + "." + k, dflt));
    const control::AirspeedHoldGains hold = control::read_airspeed_hold(r);
    control::LawSetup s(control::ControllerFactory([d, values, hold](const control::ControllerContext& ctx) -> std::unique_ptr<control::Controller> {
      return std::make_unique<PythonLaw>(d, values, ctx, hold);
    }));
    s.provenance = {{"python_law_" + name, d.origin}};
    s.exclusive = true;  // its runs take turns (python_law_turn) for their whole flight
    return s;
  };
  return info;
}

void register_law(const std::string& name, py::object cls, const std::vector<std::pair<std::string, double>>& settings,
                  const std::map<std::string, std::string>& units, const std::string& summary, bool fault_estimates, bool gyro_estimates,
                  const std::string& origin) {
  entering("register_law");
  auto& reg = control::controller_registry();
  PyLawDef def{name, std::make_shared<PyRef>(std::move(cls)), settings, origin};
  const control::ControllerInfo info = python_law_info(def, units, summary, fault_estimates, gyro_estimates);
  const auto alone = lock_without_gil<std::unique_lock<std::shared_mutex>>(g_registry_lock);
  const std::lock_guard<std::mutex> l(g_laws_mutex);
  const bool python = py_laws().count(name) > 0;
  if (reg.find(name) && !python) throw InputError("", 0, "register_law", "'" + name + "' is a law of ftcmc's (" + reg.names() + "): choose another name");
  try {
    if (python) reg.replace(info);
    else reg.add(info);
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, "register_law", e.what());
  }
  py_laws()[name] = std::move(def);
  if (python) ++g_law_generation;
}

py::list controllers() {
  const auto shared = lock_without_gil<Shared>(g_registry_lock);
  py::list l;
  for (const auto& law : control::controller_registry().all()) {
    py::dict x;
    x["name"] = law.name;
    x["summary"] = law.summary;
    x["fault_estimates"] = law.fault_estimates;
    x["gyro_estimates"] = law.gyro_estimates;
    x["python"] = py_laws().count(law.name) > 0;
    l.append(x);
  }
  return l;
}

}  // namespace

PYBIND11_MODULE(_ftcmc, m) {
  m.doc() = "ftcmc's simulator, campaigns and laws (the package ftcmc wraps this)";
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<SolveError> solve_error(m, "SolveError", PyExc_ValueError);
  if (control::fmu_inputs().size() + 2 != kLawInputs) throw std::logic_error("_ftcmc: the law's input table changed");
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      input_error(e.what());
    } catch (const SolveError& e) {
      solve_error(e.what());
    } catch (const IoError& e) {
      PyErr_SetString(PyExc_OSError, e.what());
    }
  });
  m.attr("version") = FTCMC_VERSION;
  m.attr("git_commit") = FTCMC_GIT_COMMIT;
  m.def("_set_data_dir", &io::set_data_dir);
  m.def("metric_schema", &metric_schema);
  m.def("status_names", &status_names);
  m.def("law_inputs", [] { return signal_table(control::fmu_inputs()); });
  m.def("law_outputs", [] { return signal_table(control::fmu_outputs()); });
  m.def("law_context", [] { return signal_table(control::fmu_context_parameters()); });
  m.def("simulate", &simulate, py::arg("scenario"), py::arg("sets"), py::arg("history"));
  m.def("run_campaign", &run_campaign, py::arg("args"));
  m.def("register_law", &register_law);
  m.def("controllers", &controllers);
  py::class_<Campaign>(m, "Campaign")
      .def(py::init<const std::string&, const Sets&>())
      .def_property_readonly("path", [](const Campaign& c) { return c.spec().path; })
      .def_property_readonly("text", [](const Campaign& c) { return c.spec().effective_text; })
      .def_property_readonly("runs", [](const Campaign& c) { return c.spec().runs; })
      .def_property_readonly("seed", [](const Campaign& c) { return c.spec().seed; })
      .def_property_readonly("variants", [](const Campaign& c) { return c.spec().variants; })
      .def_property_readonly("saltelli", [](const Campaign& c) { return c.spec().design == campaign::Design::Saltelli; })
      .def_property_readonly("dispersions", &Campaign::dispersions)
      .def("coordinates", &Campaign::coordinates)
      .def("values", &Campaign::values)
      .def("from_normal", &Campaign::from_normal)
      .def("design", &Campaign::design)
      .def("evaluate", &Campaign::evaluate)
      .def("replay", &Campaign::replay);
}
