#include "campaign/output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <sstream>

#include "campaign/record.h"
#include "stats/stats.h"
#include "io/hdf5_file.h"
#include "io/ini.h"
#include "util/error.h"
#include "util/json.h"
#include "version.h"

namespace ftcmc::campaign {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const double kLevels[3] = {0.5, 0.9, 0.99};

std::string units_of_key(const std::string& k) {
  auto ends = [&](const char* s) {
    const std::string t = s;
    return k.size() >= t.size() && k.compare(k.size() - t.size(), t.size(), t) == 0;
  };
  if (ends("_deg_s2")) return "deg/s^2";
  if (ends("_deg_s")) return "deg/s";
  if (ends("_deg")) return "deg";
  if (ends("onset") || ends("_end") || ends(".end") || ends("transient") || ends("tau") || ends("duration")) return "s";
  if (ends("airspeed") || ends("airspeed_min") || ends("airspeed_max")) return "m/s";
  return "1";
}

std::string status_enum() {
  std::string s;
  for (int i = 0; i < sim::kRunStatusCount; ++i)
    s.append(i ? "," : "").append(std::to_string(i)).append(":").append(sim::status_name(static_cast<sim::RunStatus>(i)));
  return s;
}

// The columns of the file being assembled, read back in blocks for its summary.
class WriterRows : public RowColumns {
 public:
  WriterRows(H5Writer& w, long rows) : w_(w), n_(static_cast<std::size_t>(rows)) {}
  std::size_t rows() const override { return n_; }
  std::size_t length(const std::string& c) const override { return w_.length(c); }
  void read(const std::string& c, std::size_t offset, std::size_t count, double* out) const override { w_.read_block(c, offset, count, out); }

 private:
  H5Writer& w_;
  std::size_t n_;
};

}  // namespace

JournalSource::JournalSource(const std::string& path, const JournalScan& scan) : reader_(path, scan.header), entries_(scan.entries) {
  std::stable_sort(entries_.begin(), entries_.end(), [](const JournalEntry& a, const JournalEntry& b) {
    return a.run != b.run ? a.run < b.run : a.variant < b.variant;
  });
  entries_.erase(std::unique(entries_.begin(), entries_.end(), [](const JournalEntry& a, const JournalEntry& b) {
                   return a.run == b.run && a.variant == b.variant;
                 }), entries_.end());
}

void JournalSource::read(std::size_t first, std::size_t count, std::vector<campaign::RunRecord>& out) {
  out.clear();
  for (std::size_t i = first; i < first + count && i < entries_.size(); ++i) out.push_back(reader_.read(entries_[i]));
}

struct H5CampaignSource::Impl {
  H5Reader f;
  const campaign::CampaignSpec& c;
  std::map<std::pair<std::int64_t, std::int64_t>, std::size_t> history_row;  // (run, variant) -> table row
  std::vector<std::int64_t> history_len;
  std::size_t history_cols = 0;
  std::int64_t last_key = -1;
  std::size_t next_row = 0;  // rows before it were read in order, and their order checked
  Impl(const std::string& file, const campaign::CampaignSpec& spec) : f(file), c(spec) {}
  [[noreturn]] void bad(const std::string& what) const { throw InputError(f.path(), 0, "", what); }
};

H5CampaignSource::H5CampaignSource(const std::string& file, const campaign::CampaignSpec& c) : impl_(new Impl(file, c)) {
  try {
    Impl& m = *impl_;
    const auto version = m.f.attribute_if("/", "format_version");
    if (!version || *version != kCampaignFormatVersion) m.bad("not an ftcmc campaign file of format version 1");
    std::string dkeys;
    for (const auto& d : c.dispersions) dkeys += (dkeys.empty() ? "" : ",") + d.key;
    if (m.f.attribute("/", "dispersed_keys") != dkeys) m.bad("its dispersed keys differ from the campaign's");
    rows_ = m.f.length("/runs/run");
    if (rows_ > static_cast<std::size_t>(c.runs) * c.variants.size()) m.bad("/runs holds more rows than the campaign has runs");
    for (const auto& fld : sim::metric_fields())
      if (m.f.length(std::string("/runs/") + fld.name) != rows_) m.bad(std::string("/runs/") + fld.name + " is missing or of another length");
    for (const auto& d : c.dispersions)
      if (m.f.length("/runs/" + d.key) != rows_) m.bad("/runs/" + d.key + " is missing or of another length");
    for (const char* col : {"/runs/variant", "/runs/status", "/runs/t_fail", "/runs/reason"})
      if (m.f.length(col) != rows_) m.bad(std::string(col) + " is missing or of another length");
    if (m.f.has("/timeseries/index_run")) {
      const auto ir = m.f.ints("/timeseries/index_run"), iv = m.f.ints("/timeseries/index_variant");
      m.history_len = m.f.ints("/timeseries/length");
      if (iv.size() != ir.size() || m.history_len.size() != ir.size()) m.bad("/timeseries indices differ in length");
      const auto channels = sim::closed_loop_channels();
      for (const auto& ch : channels) {
        const auto [r, cols] = m.f.shape2("/timeseries/" + ch.name);
        if (r != ir.size()) m.bad("/timeseries/" + ch.name + " does not have a row per index");
        m.history_cols = cols;
      }
      for (std::size_t i = 0; i < ir.size(); ++i) {
        if (m.history_len[i] < 0 || static_cast<std::size_t>(m.history_len[i]) > m.history_cols) m.bad("/timeseries/length is out of range");
        if (!m.history_row.emplace(std::make_pair(ir[i], iv[i]), i).second) m.bad("/timeseries holds a (run, variant) twice");
      }
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

H5CampaignSource::~H5CampaignSource() { delete impl_; }

void H5CampaignSource::read(std::size_t first, std::size_t count, std::vector<campaign::RunRecord>& out) {
  Impl& m = *impl_;
  count = std::min(count, rows_ - std::min(first, rows_));
  std::vector<double> run(count), var(count), st(count), tf(count);
  m.f.read_doubles("/runs/run", first, count, run.data());
  m.f.read_doubles("/runs/variant", first, count, var.data());
  m.f.read_doubles("/runs/status", first, count, st.data());
  m.f.read_doubles("/runs/t_fail", first, count, tf.data());
  const auto reason = m.f.read_strings("/runs/reason", first, count);
  std::vector<std::vector<double>> in(m.c.dispersions.size(), std::vector<double>(count));
  for (std::size_t j = 0; j < m.c.dispersions.size(); ++j) m.f.read_doubles("/runs/" + m.c.dispersions[j].key, first, count, in[j].data());
  std::vector<std::vector<double>> mv(sim::kMetricCount, std::vector<double>(count));
  for (int j = 0; j < sim::kMetricCount; ++j)
    m.f.read_doubles(std::string("/runs/") + sim::metric_fields()[static_cast<std::size_t>(j)].name, first, count,
                     mv[static_cast<std::size_t>(j)].data());
  const auto channels = sim::closed_loop_channels();
  const std::size_t V = m.c.variants.size();
  const bool in_order = first == m.next_row;
  if (in_order) m.next_row = first + count;
  out.assign(count, {});
  std::vector<float> row(m.history_cols);
  for (std::size_t i = 0; i < count; ++i) {
    campaign::RunRecord& r = out[i];
    const auto whole = [&](double x, double limit, const char* what) {
      if (!(x >= 0 && x < limit && x == std::floor(x)))
        m.bad(std::string("/runs/") + what + "[" + std::to_string(first + i) + "] = " + JsonObject::number(x) + " is out of range");
      return static_cast<std::uint32_t>(x);
    };
    r.run = whole(run[i], static_cast<double>(m.c.runs), "run");
    r.variant = whole(var[i], static_cast<double>(V), "variant");
    r.status = static_cast<std::int32_t>(whole(st[i], sim::kRunStatusCount, "status"));
    const std::int64_t key = static_cast<std::int64_t>(r.run) * static_cast<std::int64_t>(V) + r.variant;
    if (in_order) {
      if (key <= m.last_key) m.bad("/runs is not sorted by run and variant, or holds a row twice (row " + std::to_string(first + i) + ")");
      m.last_key = key;
    }
    r.t_fail = tf[i];
    r.reason = reason[i];
    for (std::size_t j = 0; j < in.size(); ++j) r.inputs.push_back(in[j][i]);
    for (int j = 0; j < sim::kMetricCount; ++j) r.metrics[static_cast<std::size_t>(j)] = mv[static_cast<std::size_t>(j)][i];
    const auto h = m.history_row.find({r.run, r.variant});
    if (h != m.history_row.end()) {
      r.samples = static_cast<std::uint32_t>(m.history_len[h->second]);
      r.history.resize(static_cast<std::size_t>(r.samples) * channels.size());
      for (std::size_t ch = 0; ch < channels.size(); ++ch) {
        m.f.read_row("/timeseries/" + channels[ch].name, h->second, m.history_cols, row.data());
        for (std::uint32_t k = 0; k < r.samples; ++k) r.history[k * channels.size() + ch] = row[k];
      }
    }
  }
}

AssemblyReport assemble_campaign(const std::string& out, RecordSource& src, const campaign::CampaignSpec& c,
                                 const CampaignProvenance& prov) {
  // Complete means each (run, variant) exactly once: the source is sorted and has no duplicates,
  // so every record in range and the full count make the whole grid. Checked while writing.
  AssemblyReport rep;
  const std::size_t V = c.variants.size();
  const std::uint64_t expected = static_cast<std::uint64_t>(c.runs) * V;
  std::int64_t prev = -1;
  auto check_order = [&](const campaign::RunRecord& r) {
    const std::int64_t key = static_cast<std::int64_t>(r.run) * static_cast<std::int64_t>(V) + r.variant;
    if (r.run >= static_cast<std::uint64_t>(c.runs) || r.variant >= V || key <= prev)
      throw std::logic_error("assembly: records out of order or out of range");
    prev = key;
  };

  H5Writer w(out);
  char hash[20];
  std::snprintf(hash, sizeof hash, "%016llx", static_cast<unsigned long long>(prov.hash));
  std::string vnames, dkeys;
  for (auto v : c.variants) vnames += (vnames.empty() ? "" : ",") + std::string(sim::variant_name(v));
  for (const auto& d : c.dispersions) dkeys += (dkeys.empty() ? "" : ",") + d.key;
  const bool complete = src.size() == expected;
  const std::map<std::string, std::string> attrs = {
      {"format_version", kCampaignFormatVersion}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT},
      {"campaign", c.path}, {"campaign_text", c.text}, {"campaign_effective", c.effective_text},
      {"scenario", c.scenario_path}, {"scenario_text", c.scenario_text}, {"aircraft_text", prov.aircraft_text},
      {"kprime_text", prov.kprime_text}, {"hash", hash}, {"seed", std::to_string(c.seed)},
      {"design", campaign::design_name(c.design)}, {"runs", std::to_string(c.runs)}, {"variants", vnames},
      {"dispersed_keys", dkeys}, {"created", prov.created}, {"complete", complete ? "1" : "0"}};
  w.group("/runs");
  for (const auto& [k, v] : attrs) w.attribute("/", k, v);

  using CT = H5Writer::ColumnType;
  auto c_run = w.column("/runs/run", CT::Int64, "1", "run index k");
  auto c_var = w.column("/runs/variant", CT::Int64, "1", "variant index into /summary/variants");
  auto c_vname = w.column("/runs/variant_name", CT::String, "", "controller variant", 12);
  auto c_seed = w.column("/runs/seed", CT::Int64, "1", "campaign seed; streams derive from (seed, run, name)");
  auto c_status = w.column("/runs/status", CT::Int64, "1", "run status (enum attribute)");
  w.attribute("/runs/status", "enum", status_enum());
  auto c_sname = w.column("/runs/status_name", CT::String, "", "run status", 16);
  auto c_tfail = w.column("/runs/t_fail", CT::Float64, "s", "time the run failed (NaN when ok)");
  auto c_reason = w.column("/runs/reason", CT::String, "", "why the run failed", 96);
  std::vector<H5Writer::Column> c_in, c_m;
  for (const auto& d : c.dispersions) {
    c_in.push_back(w.column("/runs/" + d.key, CT::Float64, units_of_key(d.key), "dispersed: " + d.dist.text + " (as applied)"));
    if (d.dist.kind == campaign::Distribution::Kind::Choice && !d.dist.numeric_choices) {
      std::string m;
      for (std::size_t i = 0; i < d.dist.choices.size(); ++i) m += (i ? "," : "") + std::to_string(i) + ":" + d.dist.choices[i];
      w.attribute("/runs/" + d.key, "enum", m);
    }
  }
  for (const auto& m : sim::metric_fields()) c_m.push_back(w.column(std::string("/runs/") + m.name, CT::Float64, m.units, m.long_name));

  constexpr std::size_t kBlock = 2048;
  std::vector<std::size_t> with_history;
  std::uint32_t max_samples = 0;
  std::vector<campaign::RunRecord> recs;
  for (std::size_t b0 = 0; b0 < src.size(); b0 += kBlock) {
    const std::size_t n = std::min(kBlock, src.size() - b0);
    src.read(b0, n, recs);
    std::vector<std::int64_t> run(n), var(n), seed(n, static_cast<std::int64_t>(c.seed)), st(n);
    std::vector<std::string> vn(n), sn(n), rs(n);
    std::vector<double> tf(n);
    std::vector<std::vector<double>> in(c.dispersions.size(), std::vector<double>(n)), mv(sim::kMetricCount, std::vector<double>(n));
    for (std::size_t i = 0; i < n; ++i) {
      const campaign::RunRecord& r = recs[i];
      check_order(r);
      run[i] = r.run;
      var[i] = r.variant;
      vn[i] = sim::variant_name(c.variants[r.variant]);
      st[i] = r.status;
      sn[i] = sim::status_name(static_cast<sim::RunStatus>(r.status));
      tf[i] = r.t_fail;
      rs[i] = r.reason;
      for (std::size_t j = 0; j < c.dispersions.size(); ++j) in[j][i] = j < r.inputs.size() ? r.inputs[j] : kNaN;
      for (int j = 0; j < sim::kMetricCount; ++j) mv[static_cast<std::size_t>(j)][i] = r.metrics[static_cast<std::size_t>(j)];
      if (r.samples > 0) {
        with_history.push_back(b0 + i);
        max_samples = std::max(max_samples, r.samples);
      }
    }
    c_run.append_int(run.data(), n);
    c_var.append_int(var.data(), n);
    c_vname.append_strings(vn);
    c_seed.append_int(seed.data(), n);
    c_status.append_int(st.data(), n);
    c_sname.append_strings(sn);
    c_tfail.append(tf.data(), n);
    c_reason.append_strings(rs);
    for (std::size_t j = 0; j < c_in.size(); ++j) c_in[j].append(in[j].data(), n);
    for (std::size_t j = 0; j < c_m.size(); ++j) c_m[j].append(mv[j].data(), n);
  }
  for (auto* col : {&c_run, &c_var, &c_vname, &c_seed, &c_status, &c_sname, &c_tfail, &c_reason}) col->close();
  for (auto& col : c_in) col.close();
  for (auto& col : c_m) col.close();

  // Time histories of the retained runs: one float32 table per channel, a row per (run, variant).
  const auto channels = sim::closed_loop_channels();
  w.group("/timeseries");
  {
    // Rows go out in blocks of kRows (one chunk each): few HDF5 calls, bounded memory.
    constexpr std::size_t kRows = 16;
    const std::size_t nch = channels.size();
    std::vector<H5Writer::Table> tabs;
    for (const auto& ch : channels)
      tabs.push_back(w.table("/timeseries/" + ch.name, max_samples, ch.units, ch.long_name + " (rows: /timeseries/index_*)",
                             c.output.compression, std::min<std::size_t>(kRows, std::max<std::size_t>(with_history.size(), 1))));
    std::vector<std::int64_t> irun, ivar, ilen;
    std::vector<float> block(kRows * nch * max_samples);
    std::size_t in_block = 0;
    auto flush = [&] {
      for (std::size_t ch = 0; ch < nch; ++ch) tabs[ch].append_rows(block.data() + ch * kRows * max_samples, in_block);
      in_block = 0;
    };
    for (std::size_t idx : with_history) {
      src.read(idx, 1, recs);
      const campaign::RunRecord& r = recs.at(0);
      irun.push_back(r.run);
      ivar.push_back(r.variant);
      ilen.push_back(r.samples);
      for (std::size_t ch = 0; ch < nch; ++ch) {
        float* row = block.data() + (ch * kRows + in_block) * max_samples;
        std::fill(row, row + max_samples, std::numeric_limits<float>::quiet_NaN());
        for (std::uint32_t k = 0; k < r.samples; ++k) row[k] = r.history[k * nch + ch];
      }
      if (++in_block == kRows) flush();
    }
    flush();
    w.dataset_int("/timeseries/index_run", irun, "1", "run index of each history row");
    w.dataset_int("/timeseries/index_variant", ivar, "1", "variant index of each history row");
    w.dataset_int("/timeseries/length", ilen, "1", "valid samples in each row (the rest is NaN)");
    std::vector<std::string> names, units;
    for (const auto& ch : channels) names.push_back(ch.name), units.push_back(ch.units);
    w.dataset_strings("/timeseries/channel_names", names, "channels stored");
    w.dataset_strings("/timeseries/channel_units", units, "units of the channels");
  }

  std::vector<std::string> vlist;
  for (auto v : c.variants) vlist.push_back(sim::variant_name(v));
  const CampaignSummary s = summarize(WriterRows(w, static_cast<long>(src.size())), vlist, complete, 0, c.runs, out);
  write_summary(w, s);
  w.commit();
  rep.records = static_cast<long>(src.size());
  rep.complete = complete;
  return rep;
}

}  // namespace ftcmc::campaign
