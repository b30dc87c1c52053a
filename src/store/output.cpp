#include "store/output.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <set>
#include <tuple>
#include <limits>
#include <sstream>

#include "store/file_facts.h"
#include "store/record.h"
#include "sim/scenario_file.h"
#include "stats/stats.h"
#include "io/chunk_codec.h"
#include "io/hdf5_file.h"
#include "io/ini.h"
#include "util/error.h"
#include "util/json.h"
#include "util/vmath.h"
#include "version.h"
#include "store/layout.h"
#include "campaign/model.h"
#include "campaign/validity.h"

namespace ftcmc::campaign {

using namespace io;  // the generic adapters: INI, HDF5, paths

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A dispersed key's units, from the scenario keys' definitions (a key the campaign file's probes
// accepted is always defined).
std::string units_of_key(const std::string& k) { return sim::scenario_key_units(k).value_or("1"); }

std::string status_enum() {
  std::string s;
  for (int i = 0; i < sim::kRunStatusCount; ++i)
    s.append(i ? "," : "").append(std::to_string(i)).append(":").append(sim::status_name(static_cast<sim::RunStatus>(i)));
  return s;
}

// The columns of the file being assembled, read back in blocks for its summary. The summary passes
// over the run, variant and status columns beside each metric's, several times per metric (its exact
// quantiles): the blocks of those three and of the metric being read are kept, up to kKeptBytes (32
// bytes a row: 32,768 rows), so such a file is read and inflated once (the re-reads were a fifth of
// the assembly, perf); in a larger one the blocks beyond are read again, as before.
class WriterRows : public RowColumns {
 public:
  WriterRows(H5Writer& w, long rows) : w_(w), n_(static_cast<std::size_t>(rows)) {}
  std::size_t rows() const override { return n_; }
  std::size_t length(const std::string& c) const override { return w_.length(c); }
  void read(const std::string& c, std::size_t offset, std::size_t count, double* out) const override {
    const bool keyed = c == layout::kRun || c == layout::kVariant || c == layout::kStatus;
    if (!keyed && c != metric_) {
      // Another metric: the last one's blocks are not read again.
      for (auto it = kept_.begin(); it != kept_.end();)
        if (std::get<0>(it->first) == metric_) kept_bytes_ -= it->second.size() * sizeof(double), it = kept_.erase(it);
        else ++it;
      metric_ = c;
    }
    const auto key = std::make_tuple(c, offset, count);
    if (const auto it = kept_.find(key); it != kept_.end()) {
      std::copy(it->second.begin(), it->second.end(), out);
      return;
    }
    w_.read_block(c, offset, count, out);
    if (kept_bytes_ + count * sizeof(double) <= kKeptBytes) {
      kept_.emplace(key, std::vector<double>(out, out + count));
      kept_bytes_ += count * sizeof(double);
    }
  }

 private:
  static constexpr std::size_t kKeptBytes = std::size_t{1} << 20;
  H5Writer& w_;
  std::size_t n_;
  mutable std::map<std::tuple<std::string, std::size_t, std::size_t>, std::vector<double>> kept_;
  mutable std::size_t kept_bytes_ = 0;
  mutable std::string metric_;
};

}  // namespace

// ---- the journal, in output order --------------------------------------------------------------

struct JournalStream::Impl {
  std::string path;
  JournalScan scan;
  std::uint64_t begin = 0, V = 0;
  Bits present, queued;
  std::set<std::uint64_t> second_copies;  // payload offsets of records whose (run, variant) came before: rare
  std::uint64_t count = 0, duplicates = 0, with_history = 0;
  std::unique_ptr<JournalWalk> walk;
  std::unique_ptr<JournalReader> reader;
  std::uint64_t next_key = 0;  // the smallest key not yet given
  // The smallest keys ahead of next_key met in this pass: a bounded window.
  std::size_t window_size = 0;
  std::set<std::tuple<std::uint64_t, std::uint64_t, std::uint32_t>> window;  // key, payload offset, length
  std::uint64_t key(const JournalEntry& e) const { return (e.run - begin) * V + e.variant; }
};

JournalStream::JournalStream(const std::string& path, const JournalHeader& expected, std::size_t window) : impl_(new Impl) {
  try {
    Impl& m = *impl_;
    m.path = path;
    m.window_size = std::max<std::size_t>(window, 1);
    m.begin = expected.run_begin;
    m.V = expected.variants;
    m.present = Bits((expected.run_end - expected.run_begin) * expected.variants);
    m.queued = Bits(m.present.size());
    m.scan = scan_journal(path, [&](const JournalEntry& e) {
      // The header was checked against `expected` by the caller; the scan checked each record
      // against the header, so the key is in range.
      if (m.present.test(m.key(e))) {
        ++m.duplicates;
        m.second_copies.insert(e.offset);
        return;
      }
      m.present.set(m.key(e));
      ++m.count;
      if (e.samples > 0) ++m.with_history;
    });
    const JournalHeader& h = m.scan.header;
    if (!m.scan.empty && (h.run_begin != expected.run_begin || h.run_end != expected.run_end || h.variants != expected.variants ||
                          h.dims != expected.dims || h.channels != expected.channels || h.history_width != expected.history_width ||
                          h.history_level != expected.history_level || h.extra != expected.extra))
      throw InputError(path, 0, "", "the journal describes another layout of runs than its campaign");
    if (!m.scan.empty) {
      m.walk = std::make_unique<JournalWalk>(path, m.scan);
      m.reader = std::make_unique<JournalReader>(path, h);
    }
    m.next_key = m.present.next_set(0);
  } catch (...) {
    delete impl_;
    throw;
  }
}

JournalStream::~JournalStream() { delete impl_; }
std::size_t JournalStream::size() const { return impl_->count; }
std::size_t JournalStream::with_history() const { return impl_->with_history; }
const JournalScan& JournalStream::scan() const { return impl_->scan; }
const Bits& JournalStream::present() const { return impl_->present; }

bool JournalStream::next(std::size_t n, std::vector<RunRecord>& out) {
  Impl& m = *impl_;
  // Into the slots of the block before, whose memory is reused (JournalReader::read).
  std::size_t given = 0;
  const std::uint64_t end = m.present.size();
  auto give = [&](std::uint64_t offset, std::uint32_t length) {
    JournalEntry e;
    e.offset = offset;
    e.length = length;
    if (given == out.size()) out.emplace_back();
    m.reader->read(e, out[given++]);
    m.next_key = m.present.next_set(m.next_key + 1);
  };
  while (given < n && m.next_key < end) {
    // The window's smallest key is the one due: give it.
    if (!m.window.empty() && std::get<0>(*m.window.begin()) == m.next_key) {
      const auto [k, off, len] = *m.window.begin();
      m.window.erase(m.window.begin());
      give(off, len);
      continue;
    }
    JournalEntry e;
    if (!m.walk->next(e)) {
      // End of a pass without the due key: it was beyond the window. Start again from the top; the
      // keys still held are all ahead of it and stay.
      m.walk->rewind();
      for (const auto& w : m.window) m.queued.reset(std::get<0>(w));
      m.window.clear();
      continue;
    }
    const std::uint64_t k = m.key(e);
    if (k < m.next_key || m.queued.test(k) || m.second_copies.count(e.offset)) continue;  // given already, or a second copy
    if (k == m.next_key) {
      give(e.offset, e.length);
      continue;
    }
    if (m.window.size() == m.window_size) {
      if (k > std::get<0>(*m.window.rbegin())) continue;  // met again in a later pass
      m.queued.reset(std::get<0>(*m.window.rbegin()));
      m.window.erase(std::prev(m.window.end()));
    }
    m.window.emplace(k, e.offset, e.length);
    m.queued.set(k);
  }
  out.resize(given);
  return given > 0;
}

// ---- a campaign file, read back in order ----------------------------------------------------------

struct H5CampaignStream::Impl {
  H5Reader f;
  const CampaignSpec& c;
  RunRange range;
  std::size_t rows = 0, next_row = 0;
  std::int64_t last_key = -1;
  // The history rows follow the /runs order: a cursor over /timeseries/index_*, read in blocks.
  std::size_t history_rows = 0, next_history = 0;
  std::vector<double> h_run, h_var, h_len;
  std::size_t h_block_start = 0;
  bool predates = false;  ///< the previous build's file: the metrics added since are NaN, not read
  Impl(const std::string& file, const CampaignSpec& spec)
      : f(file), c(spec), predates(file_predates_added_metrics(f)) {}
  [[noreturn]] void bad(const std::string& what) const { throw InputError(f.path(), 0, "", what); }
  // index_run/_variant/length of history row i, read a block at a time.
  void history_index(std::size_t i, double& run, double& var, double& len) {
    constexpr std::size_t kBlock = 4096;
    if (h_run.empty() || i < h_block_start || i >= h_block_start + h_run.size()) {
      h_block_start = i - i % kBlock;
      const std::size_t m = std::min(kBlock, history_rows - h_block_start);
      h_run.resize(m), h_var.resize(m), h_len.resize(m);
      f.read_doubles(layout::kIndexRun, h_block_start, m, h_run.data());
      f.read_doubles(layout::kIndexVariant, h_block_start, m, h_var.data());
      f.read_doubles(layout::kLength, h_block_start, m, h_len.data());
    }
    run = h_run[i - h_block_start], var = h_var[i - h_block_start], len = h_len[i - h_block_start];
  }
};

H5CampaignStream::H5CampaignStream(const std::string& file, const CampaignSpec& c) : impl_(new Impl(file, c)) {
  try {
    Impl& m = *impl_;
    const auto version = m.f.attribute_if("/", "format_version");
    if (!version || *version != kCampaignFormatVersion) m.bad("not an ftcmc campaign file of format version 1");
    std::string dkeys;
    for (const auto& d : c.dispersions) dkeys += (dkeys.empty() ? "" : ",") + d.key;
    if (m.f.attribute("/", "dispersed_keys") != dkeys) m.bad("its dispersed keys differ from the campaign's");
    m.range = {0, c.runs};
    if (const auto rb = m.f.attribute_if("/", "run_begin")) {
      const auto b = parse_integer(*rb), e = parse_integer(m.f.attribute("/", "run_end"));
      if (!b || !e || *b < 0 || *e <= *b || *e > c.runs) m.bad("its run range is not a range of the campaign's runs");
      m.range.begin = static_cast<long>(*b), m.range.end = static_cast<long>(*e);
    }
    m.rows = m.f.length(layout::kRun);
    if (m.rows > static_cast<std::size_t>(m.range.end - m.range.begin) * c.variants.size()) m.bad("/runs holds more rows than its run range");
    for (const auto& fld : metric_fields())
      if (!(m.predates && metric_added_since(fld.name)) && m.f.length(layout::kRunsPrefix + fld.name) != m.rows) m.bad(layout::kRunsPrefix + fld.name + " is missing or of another length");
    for (const auto& d : c.dispersions)
      if (m.f.length(layout::kRunsPrefix + d.key) != m.rows) m.bad(layout::kRunsPrefix + d.key + " is missing or of another length");
    for (const auto& x : c.extra_columns)
      if (m.f.length(layout::kRunsPrefix + x.name) != m.rows) m.bad(layout::kRunsPrefix + x.name + " is missing or of another length");
    for (const std::string& col : {layout::kVariant, layout::kStatus, layout::kTFail, layout::kReason})
      if (m.f.length(col) != m.rows) m.bad(std::string(col) + " is missing or of another length");
    if (m.f.has(layout::kIndexRun)) {
      m.history_rows = m.f.length(layout::kIndexRun);
      if (m.f.length(layout::kIndexVariant) != m.history_rows || m.f.length(layout::kLength) != m.history_rows)
        m.bad("/timeseries indices differ in length");
      if (m.history_rows > m.rows) m.bad("/timeseries holds more rows than /runs");
      // Tables of the campaign's width in one-row chunks of its encoding: their chunks are passed on
      // as they are.
      for (const auto& ch : sim::closed_loop_channels()) {
        const std::string t = layout::kTimeseriesPrefix + ch.name;
        const auto [r, cols] = m.f.shape2(t);
        if (r != m.history_rows) m.bad(t + " does not have a row per index");
        if (m.history_rows > 0 && (cols != c.output.history_width || !m.f.has_row_chunks(t, c.output.compression)))
          m.bad(t + " is not a table of this campaign's history width in one-row chunks of its compression");
      }
      for (std::size_t i = 0; i < m.history_rows; ++i) {
        double run, var, len;
        m.history_index(i, run, var, len);
        if (!(len >= 1 && len <= static_cast<double>(c.output.history_width) && len == std::floor(len)))
          m.bad("/timeseries/length is out of range");
      }
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

bool H5CampaignStream::predates_added_metrics() const { return impl_->predates; }

H5CampaignStream::~H5CampaignStream() { delete impl_; }
std::size_t H5CampaignStream::size() const { return impl_->rows; }
std::size_t H5CampaignStream::with_history() const { return impl_->history_rows; }

bool H5CampaignStream::next(std::size_t n, std::vector<RunRecord>& out) {
  Impl& m = *impl_;
  const std::size_t first = m.next_row, count = std::min(n, m.rows - first);
  out.assign(count, {});
  if (count == 0) return false;
  m.next_row += count;
  std::vector<double> run(count), var(count), st(count), tf(count);
  m.f.read_doubles(layout::kRun, first, count, run.data());
  m.f.read_doubles(layout::kVariant, first, count, var.data());
  m.f.read_doubles(layout::kStatus, first, count, st.data());
  m.f.read_doubles(layout::kTFail, first, count, tf.data());
  const auto reason = m.f.read_strings(layout::kReason, first, count);
  std::vector<std::vector<double>> in(m.c.dispersions.size(), std::vector<double>(count));
  for (std::size_t j = 0; j < m.c.dispersions.size(); ++j) m.f.read_doubles(layout::kRunsPrefix + m.c.dispersions[j].key, first, count, in[j].data());
  std::vector<std::vector<double>> ex(m.c.extra_columns.size(), std::vector<double>(count));
  for (std::size_t j = 0; j < ex.size(); ++j) m.f.read_doubles(layout::kRunsPrefix + m.c.extra_columns[j].name, first, count, ex[j].data());
  std::vector<std::vector<double>> mv(kMetricCount, std::vector<double>(count));
  for (int j = 0; j < kMetricCount; ++j) {
    const std::string name = metric_fields()[static_cast<std::size_t>(j)].name;
    auto& col = mv[static_cast<std::size_t>(j)];
    // A file of the build before this metric: not measured there.
    if (m.predates && metric_added_since(name)) std::fill(col.begin(), col.end(), std::numeric_limits<double>::quiet_NaN());
    else m.f.read_doubles(layout::kRunsPrefix + name, first, count, col.data());
  }
  const auto channels = sim::closed_loop_channels();
  const std::size_t V = m.c.variants.size();
  for (std::size_t i = 0; i < count; ++i) {
    RunRecord& r = out[i];
    const auto whole = [&](double x, double lo, double hi, const char* what) {
      if (!(x >= lo && x < hi && x == std::floor(x)))
        m.bad(layout::kRunsPrefix + what + "[" + std::to_string(first + i) + "] = " + JsonObject::number(x) + " is out of range");
      return static_cast<std::uint32_t>(x);
    };
    r.run = whole(run[i], static_cast<double>(m.range.begin), static_cast<double>(m.range.end), "run");
    r.variant = whole(var[i], 0, static_cast<double>(V), "variant");
    r.status = static_cast<std::int32_t>(whole(st[i], 0, sim::kRunStatusCount, "status"));
    const std::int64_t key = static_cast<std::int64_t>(r.run) * static_cast<std::int64_t>(V) + r.variant;
    if (key <= m.last_key) m.bad("/runs is not sorted by run and variant, or holds a row twice (row " + std::to_string(first + i) + ")");
    m.last_key = key;
    r.t_fail = tf[i];
    r.reason = reason[i];
    for (std::size_t j = 0; j < in.size(); ++j) r.inputs.push_back(in[j][i]);
    for (std::size_t j = 0; j < ex.size(); ++j) r.extra.push_back(ex[j][i]);
    for (int j = 0; j < kMetricCount; ++j) r.metrics[static_cast<std::size_t>(j)] = mv[static_cast<std::size_t>(j)][i];
    if (m.next_history < m.history_rows) {
      double hr, hv, hl;
      m.history_index(m.next_history, hr, hv, hl);
      if (hr == r.run && hv == r.variant) {
        r.samples = static_cast<std::uint32_t>(hl);
        r.chunks.resize(channels.size());
        const std::size_t max_chunk = io::max_encoded_bytes(m.c.output.history_width);
        for (std::size_t ch = 0; ch < channels.size(); ++ch)
          m.f.read_encoded_row(layout::kTimeseriesPrefix + channels[ch].name, m.next_history, max_chunk, r.chunks[ch]);
        ++m.next_history;
      }
    }
  }
  if (m.next_row == m.rows && m.next_history != m.history_rows)
    m.bad("/timeseries holds rows of (run, variant) that /runs does not, or not in its order");
  return true;
}

// ---- the file -------------------------------------------------------------------------------------

std::map<std::string, std::string> law_provenance_attributes(const CampaignSpec& c) {
  std::map<std::string, std::string> a;
  if (!c.model) return a;
  const sim::Scenario base = c.model->base();
  for (const auto& v : c.variants)
    if (const auto it = base.controller.configured.find(v); it != base.controller.configured.end())
      for (const auto& [k, val] : it->second.provenance) a[k] = val;
  return a;
}

std::map<std::string, std::string> campaign_attributes(const CampaignSpec& c, const CampaignProvenance& p) {
  const std::string hash = hash_text(p.hash);
  const std::string schema = record_schema_hex();
  std::string vnames, dkeys;
  for (const auto& v : c.variants) vnames += (vnames.empty() ? "" : ",") + v;
  for (const auto& d : c.dispersions) dkeys += (dkeys.empty() ? "" : ",") + d.key;
  std::map<std::string, std::string> a = {
      {"format_version", kCampaignFormatVersion}, {"ftcmc_version", FTCMC_VERSION}, {"git_commit", FTCMC_GIT_COMMIT}, {"math", vm::kMathName},
      {"campaign", c.path}, {"campaign_text", c.text}, {"campaign_effective", c.effective_text},
      {"scenario", c.scenario_path}, {"scenario_text", c.scenario_text}, {"aircraft_text", p.aircraft_text},
      {"kprime_text", p.kprime_text}, {"hash", hash}, {"schema_hash", schema}, {"seed", std::to_string(c.seed)},
      {"design", design_name(c.design)}, {"runs", std::to_string(c.runs)}, {"variants", vnames}, {"dispersed_keys", dkeys},
      {"created", p.created}, {"command", p.command}, {"run_begin", std::to_string(p.range.begin)},
      {"run_end", std::to_string(p.range.end)}};
  if (c.design == Design::Saltelli) a["base_points"] = std::to_string(c.base_points);
  if (p.range.is_shard()) {
    a["shard_index"] = std::to_string(p.range.shard);
    a["shard_count"] = std::to_string(p.range.shards);
  }
  if (!p.merged_from.empty()) a["merged_from"] = p.merged_from;
  if (!p.simd.empty()) a["simd"] = p.simd;
  for (const auto& [k, v] : law_provenance_attributes(c)) a[k] = v;
  return a;
}

std::string runs_text(long begin, long end) {
  if (end - begin == 1) return "run " + std::to_string(begin);
  return "runs " + std::to_string(begin) + ".." + std::to_string(end - 1);
}

AssemblyReport assemble_campaign(const std::string& out, RecordStream& src, const CampaignSpec& c,
                                 const std::map<std::string, std::string>& attributes, const RunRange& range,
                                 const std::function<void(io::H5Writer&)>& add, bool require_complete) {
  // Complete means each (run, variant) of the range exactly once: the stream gives them in strictly
  // increasing order (checked here), so every record in range and the full count make the whole grid.
  AssemblyReport rep;
  const std::size_t V = c.variants.size();
  const std::uint64_t expected = static_cast<std::uint64_t>(range.end - range.begin) * V;
  std::int64_t prev = -1;
  auto check_order = [&](const RunRecord& r) {
    const std::int64_t key = static_cast<std::int64_t>(r.run) * static_cast<std::int64_t>(V) + r.variant;
    if (r.run < static_cast<std::uint64_t>(range.begin) || r.run >= static_cast<std::uint64_t>(range.end) || r.variant >= V || key <= prev)
      throw std::logic_error("assembly: records out of order or out of range");
    prev = key;
  };

  const bool complete = src.size() == expected;
  if (require_complete && !complete)
    throw std::logic_error("assembly: " + std::to_string(src.size()) + " records for the " + std::to_string(expected) + " of a complete file");
  H5Writer w(out);
  w.group(layout::kRuns);
  for (const auto& [k, v] : attributes) w.attribute("/", k, v);
  w.attribute("/", "complete", std::string(complete ? "1" : "0"));

  using CT = H5Writer::ColumnType;
  auto c_run = w.column(layout::kRun, CT::Int64, "1", "run index k");
  auto c_var = w.column(layout::kVariant, CT::Int64, "1", "variant index into /summary/variants");
  std::size_t vname_width = 12;  // the shipped names fit; a longer registered name widens the column
  for (const auto& v : c.variants) vname_width = std::max(vname_width, v.size());
  auto c_vname = w.column(layout::kVariantName, CT::String, "", "controller variant", vname_width);
  auto c_seed = w.column(layout::kSeed, CT::Int64, "1", "campaign seed; streams derive from (seed, run, name)");
  auto c_status = w.column(layout::kStatus, CT::Int64, "1", "run status (enum attribute)");
  w.attribute(layout::kStatus, "enum", status_enum());
  auto c_sname = w.column(layout::kStatusName, CT::String, "", "run status", 16);
  auto c_tfail = w.column(layout::kTFail, CT::Float64, "s", "time the run failed (NaN when ok)");
  auto c_reason = w.column(layout::kReason, CT::String, "", "why the run failed", 96);
  std::vector<H5Writer::Column> c_in, c_m;
  for (const auto& d : c.dispersions) {
    c_in.push_back(w.column(layout::kRunsPrefix + d.key, CT::Float64, units_of_key(d.key), "dispersed: " + d.dist.text + " (as applied)"));
    if (d.dist.kind == Distribution::Kind::Choice && !d.dist.numeric_choices) {
      std::string m;
      for (std::size_t i = 0; i < d.dist.choices.size(); ++i) m += (i ? "," : "") + std::to_string(i) + ":" + d.dist.choices[i];
      w.attribute(layout::kRunsPrefix + d.key, "enum", m);
    }
  }
  for (const auto& m : metric_fields()) c_m.push_back(w.column(layout::kRunsPrefix + m.name, CT::Float64, m.units, m.long_name));
  const bool saltelli = c.design == Design::Saltelli;
  const std::uint64_t rows_per_base = saltelli_rows(c.dispersions.size());
  std::vector<H5Writer::Column> c_salt;
  if (saltelli) {
    c_salt.push_back(w.column(layout::kSaltelliSample, CT::Int64, "1", "Saltelli base point k: run / (d + 2)"));
    c_salt.push_back(w.column(layout::kSaltelliBlock, CT::Int64, "1",
                              "Saltelli block: 0 = A, 1 = B, 1 + i = AB^(i) (i = 1..d in the order of dispersed_keys)"));
  }
  std::vector<H5Writer::Column> c_extra;
  for (const auto& x : c.extra_columns) c_extra.push_back(w.column(layout::kRunsPrefix + x.name, x.integer ? CT::Int64 : CT::Float64, x.units, x.long_name));
  // Rows whose inputs pass a model's data range, marked when the range's design reaches past one.
  const ValidityReport validity = check_validity(c, range.begin, range.end);
  std::vector<H5Writer::Column> c_valid;
  if (validity.any()) {
    w.attribute("/", "validity", validity.text());
    c_valid.push_back(w.column(layout::kBeyondValidity, CT::Int64, "1", "1 where the run's inputs pass a model's data range (attribute validity)"));
  }

  // Time histories of the retained runs: one float32 table per channel, a row per (run, variant), in
  // the /runs order, each row one chunk, written as the workers encoded it.
  const auto channels = sim::closed_loop_channels();
  const std::size_t nch = channels.size();
  const std::size_t width = c.output.history_width;
  w.group(layout::kTimeseries);
  std::vector<H5Writer::Table> tabs;
  for (const auto& ch : channels)
    tabs.push_back(w.table(layout::kTimeseriesPrefix + ch.name, width, ch.units, ch.long_name + " (rows: /timeseries/index_*)",
                           c.output.compression, 1));
  auto c_irun = w.column(layout::kIndexRun, CT::Int64, "1", "run index of each history row");
  auto c_ivar = w.column(layout::kIndexVariant, CT::Int64, "1", "variant index of each history row");
  auto c_ilen = w.column(layout::kLength, CT::Int64, "1", "valid samples in each row (the rest is NaN)");
  std::vector<std::int64_t> irun, ivar, ilen;
  auto flush_index = [&] {
    c_irun.append_int(irun.data(), irun.size());
    c_ivar.append_int(ivar.data(), ivar.size());
    c_ilen.append_int(ilen.data(), ilen.size());
    irun.clear(), ivar.clear(), ilen.clear();
  };

  // Records are read in the stream's blocks (a journal's a few at a time, each history written as it
  // comes and its memory then reused by the next: 2048 histories held at once were 80 MB of fresh
  // pages); the /runs columns are appended in blocks of kBlock rows. The HDF5 calls come in the same
  // order whatever the stream's block.
  constexpr std::size_t kBlock = 2048;
  const std::size_t read_block = std::max<std::size_t>(src.block(), 1);
  std::vector<RunRecord> got, recs;  // recs: the block's rows, without their histories
  std::size_t n = 0;
  auto append_block = [&] {
    std::vector<std::int64_t> run(n), var(n), seed(n, static_cast<std::int64_t>(c.seed)), st(n);
    std::vector<std::string> vn(n), sn(n), rs(n);
    std::vector<double> tf(n);
    std::vector<std::vector<double>> in(c.dispersions.size(), std::vector<double>(n)), mv(kMetricCount, std::vector<double>(n));
    for (std::size_t i = 0; i < n; ++i) {
      const RunRecord& r = recs[i];
      run[i] = r.run;
      var[i] = r.variant;
      vn[i] = c.variants[r.variant];
      st[i] = r.status;
      sn[i] = sim::status_name(static_cast<sim::RunStatus>(r.status));
      tf[i] = r.t_fail;
      rs[i] = r.reason;
      for (std::size_t j = 0; j < c.dispersions.size(); ++j) in[j][i] = j < r.inputs.size() ? r.inputs[j] : kNaN;
      for (int j = 0; j < kMetricCount; ++j) mv[static_cast<std::size_t>(j)][i] = r.metrics[static_cast<std::size_t>(j)];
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
    if (saltelli) {
      std::vector<std::int64_t> sample(n), block(n);
      for (std::size_t i = 0; i < n; ++i) {
        sample[i] = static_cast<std::int64_t>(recs[i].run / rows_per_base);
        block[i] = static_cast<std::int64_t>(recs[i].run % rows_per_base);
      }
      c_salt[0].append_int(sample.data(), n);
      c_salt[1].append_int(block.data(), n);
    }
    if (!c_valid.empty()) {
      std::vector<std::int64_t> b(n);
      for (std::size_t i = 0; i < n; ++i) b[i] = validity.beyond[static_cast<std::size_t>(static_cast<long>(recs[i].run) - range.begin)];
      c_valid[0].append_int(b.data(), n);
    }
    for (std::size_t j = 0; j < c_extra.size(); ++j) {
      std::vector<double> x(n);
      for (std::size_t i = 0; i < n; ++i) {
        if (recs[i].extra.size() != c_extra.size()) throw std::logic_error("assembly: a record without the campaign's extra columns");
        x[i] = recs[i].extra[j];
      }
      if (c.extra_columns[j].integer) {
        std::vector<std::int64_t> xi(n);
        for (std::size_t i = 0; i < n; ++i) xi[i] = static_cast<std::int64_t>(x[i]);
        c_extra[j].append_int(xi.data(), n);
      } else {
        c_extra[j].append(x.data(), n);
      }
    }
    n = 0;
  };
  while (src.next(read_block, got)) {
    for (const RunRecord& r : got) {
      check_order(r);
      if (r.samples > 0) {
        if (r.chunks.size() != nch || r.samples > width) throw std::logic_error("assembly: a history of another layout");
        for (std::size_t ch = 0; ch < nch; ++ch) tabs[ch].append_encoded_row(r.chunks[ch]);
        irun.push_back(r.run), ivar.push_back(r.variant), ilen.push_back(r.samples);
        if (irun.size() == 4096) flush_index();
      }
      ++rep.records;
      if (n == recs.size()) recs.emplace_back();
      RunRecord& row = recs[n++];
      row.run = r.run;
      row.variant = r.variant;
      row.status = r.status;
      row.t_fail = r.t_fail;
      row.reason = r.reason;
      row.inputs = r.inputs;
      row.extra = r.extra;
      row.metrics = r.metrics;
      row.samples = r.samples;
      if (n == kBlock) append_block();
    }
  }
  if (n > 0) append_block();
  flush_index();
  if (static_cast<std::size_t>(rep.records) != src.size()) throw std::logic_error("assembly: the stream gave another count than it said");
  for (auto* col : {&c_run, &c_var, &c_vname, &c_seed, &c_status, &c_sname, &c_tfail, &c_reason, &c_irun, &c_ivar, &c_ilen}) col->close();
  for (auto& col : c_in) col.close();
  for (auto& col : c_m) col.close();
  for (auto& col : c_salt) col.close();
  for (auto& col : c_extra) col.close();
  for (auto& col : c_valid) col.close();
  for (auto& t : tabs) t.close();
  {
    std::vector<std::string> names, units;
    for (const auto& ch : channels) names.push_back(ch.name), units.push_back(ch.units);
    w.dataset_strings(layout::kChannelNames, names, "channels stored");
    w.dataset_strings(layout::kChannelUnits, units, "units of the channels");
  }

  if (require_complete && static_cast<std::uint64_t>(rep.records) != expected) throw std::logic_error("assembly: an incomplete stream");
  std::vector<std::string> vlist;
  for (const auto& v : c.variants) vlist.push_back(v);
  SummaryRows of;
  if (c.design == Design::Points) of.of = SummaryRows::Of::Search;
  if (c.design == Design::Saltelli) of = {SummaryRows::Of::Saltelli, saltelli_rows(c.dispersions.size())};
  const CampaignSummary s = summarize(WriterRows(w, rep.records), vlist, complete, range.begin, range.end, out, of);
  write_summary(w, s);
  if (add) add(w);
  w.commit();
  rep.complete = complete;
  return rep;
}

}  // namespace ftcmc::campaign
