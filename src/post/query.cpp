#include "post/query.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "io/hdf5_file.h"
#include "campaign/design.h"
#include "io/ini.h"
#include "post/summary_text.h"
#include "sim/monitor.h"
#include "store/layout.h"
#include "store/record.h"
#include "util/error.h"
#include "util/json.h"

namespace ftcmc::campaign {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kBlock = 8192;   // rows per read
constexpr std::size_t kSpan = 65536;   // a subset's read covers at most this many rows of the file
constexpr std::size_t kMaxDistinct = 24;  // --by without bins: at most this many values
constexpr std::size_t kMaxCombinations = 200;  // several --by: at most this many groups

bool truthy(double x) { return x != 0 && !std::isnan(x); }

std::string num_text(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// The expression: a recursive-descent parser into a tree, evaluated by walking it.

struct RowExpr::Node {
  enum class Kind { Number, Name, Word, Negate, Not, Binary, Call } kind = Kind::Number;
  double number = 0;
  int name = -1;            // index into names_
  std::string word, op;     // a string literal; an operator or a function's name
  std::size_t at = 0;       // where it starts in the text
  std::vector<std::unique_ptr<Node>> args;
};

namespace {

class Parser {
 public:
  Parser(const std::string& text, const std::string& option, std::vector<std::string>& names)
      : t_(text), option_(option), names_(names) {}

  std::unique_ptr<RowExpr::Node> parse() {
    auto n = disjunction();
    skip();
    if (i_ < t_.size()) fail("unexpected '" + t_.substr(i_, 12) + "'");
    return n;
  }

 private:
  using NodeP = std::unique_ptr<RowExpr::Node>;
  using K = RowExpr::Node::Kind;

  [[noreturn]] void fail(const std::string& what) const {
    throw InputError("", 0, option_,
                     "'" + escaped_excerpt(t_, 120) + "', at character " + std::to_string(i_ + 1) + ": " + what +
                         " (an expression: numbers, \"words\", /runs column names, failed, file, + - * / ^, < <= > >= == !=, "
                         "and or not, abs sqrt exp log min max isnan)");
  }
  void skip() {
    while (i_ < t_.size() && std::isspace(static_cast<unsigned char>(t_[i_]))) ++i_;
  }
  bool accept(const std::string& tok) {
    skip();
    if (t_.compare(i_, tok.size(), tok) != 0) return false;
    // A word operator must end at a word boundary ("order" is a name, not "or" + "der").
    if (std::isalpha(static_cast<unsigned char>(tok[0]))) {
      const std::size_t e = i_ + tok.size();
      if (e < t_.size() && (std::isalnum(static_cast<unsigned char>(t_[e])) || t_[e] == '_' || t_[e] == '.')) return false;
    }
    i_ += tok.size();
    return true;
  }
  NodeP make(K k, std::size_t at) {
    auto n = std::make_unique<RowExpr::Node>();
    n->kind = k;
    n->at = at;
    return n;
  }
  NodeP binary(const std::string& op, NodeP a, NodeP b) {
    auto n = make(K::Binary, a->at);
    n->op = op;
    n->args.push_back(std::move(a));
    n->args.push_back(std::move(b));
    return n;
  }
  NodeP disjunction() {
    auto a = conjunction();
    while (accept("or") || accept("||")) a = binary("or", std::move(a), conjunction());
    return a;
  }
  NodeP conjunction() {
    auto a = negation();
    while (accept("and") || accept("&&")) a = binary("and", std::move(a), negation());
    return a;
  }
  NodeP negation() {
    skip();
    const std::size_t at = i_;
    if (accept("not") || (t_.compare(i_, 1, "!") == 0 && t_.compare(i_, 2, "!=") != 0 && accept("!"))) {
      auto n = make(K::Not, at);
      n->args.push_back(negation());
      return n;
    }
    return comparison();
  }
  NodeP comparison() {
    auto a = sum();
    for (const char* op : {"<=", ">=", "==", "!=", "<", ">", "="}) {
      if (accept(op)) {
        const std::string o = std::string(op) == "=" ? "==" : op;
        auto n = binary(o, std::move(a), sum());
        skip();
        for (const char* again : {"<", ">", "=", "!="})
          if (t_.compare(i_, std::string(again).size(), again) == 0) fail("comparisons do not chain: write a < x and x < b");
        return n;
      }
    }
    return a;
  }
  NodeP sum() {
    auto a = product();
    for (;;) {
      if (accept("+")) a = binary("+", std::move(a), product());
      else if (accept("-")) a = binary("-", std::move(a), product());
      else return a;
    }
  }
  NodeP product() {
    auto a = unary();
    for (;;) {
      if (accept("*")) a = binary("*", std::move(a), unary());
      else if (accept("/")) a = binary("/", std::move(a), unary());
      else return a;
    }
  }
  NodeP unary() {
    skip();
    const std::size_t at = i_;
    if (accept("-")) {
      auto n = make(K::Negate, at);
      n->args.push_back(unary());
      return n;
    }
    if (accept("+")) return unary();
    auto a = atom();
    if (accept("^")) return binary("^", std::move(a), unary());  // right-associative, above unary minus
    return a;
  }
  NodeP atom() {
    skip();
    const std::size_t at = i_;
    if (i_ >= t_.size()) fail("the expression ends where a value was expected");
    const char c = t_[i_];
    if (accept("(")) {
      auto n = disjunction();
      if (!accept(")")) fail("a ')' is missing");
      return n;
    }
    if (c == '"' || c == '\'') {
      const std::size_t end = t_.find(c, i_ + 1);
      if (end == std::string::npos) fail("a string is not closed");
      auto n = make(K::Word, at);
      n->word = t_.substr(i_ + 1, end - i_ - 1);
      i_ = end + 1;
      return n;
    }
    if (std::isdigit(static_cast<unsigned char>(c)) || c == '.') {
      std::size_t e = i_;
      while (e < t_.size() && (std::isalnum(static_cast<unsigned char>(t_[e])) || t_[e] == '.' ||
                               ((t_[e] == '+' || t_[e] == '-') && (t_[e - 1] == 'e' || t_[e - 1] == 'E'))))
        ++e;
      const auto v = io::parse_number(t_.substr(i_, e - i_));
      if (!v) fail("'" + t_.substr(i_, e - i_) + "' is not a number");
      auto n = make(K::Number, at);
      n->number = *v;
      i_ = e;
      return n;
    }
    if (std::isalpha(static_cast<unsigned char>(c)) || c == '_') {
      std::size_t e = i_;
      while (e < t_.size() && (std::isalnum(static_cast<unsigned char>(t_[e])) || t_[e] == '_' || t_[e] == '.')) ++e;
      const std::string id = t_.substr(i_, e - i_);
      for (const char* reserved : {"and", "or", "not"})
        if (id == reserved) fail("'" + id + "' where a value was expected");
      i_ = e;
      if (accept("(")) {
        static const std::pair<const char*, int> functions[] = {{"abs", 1}, {"sqrt", 1}, {"exp", 1}, {"log", 1},
                                                                {"isnan", 1}, {"min", 2}, {"max", 2}};
        int arity = -1;
        for (const auto& [name, k] : functions)
          if (id == name) arity = k;
        if (arity < 0) {
          i_ = at;
          fail("no function '" + id + "'");
        }
        auto n = make(K::Call, at);
        n->op = id;
        if (!accept(")")) {
          do n->args.push_back(disjunction());
          while (accept(","));
          if (!accept(")")) fail("a ')' is missing after the arguments of " + id);
        }
        if (static_cast<int>(n->args.size()) != arity) {
          i_ = at;
          fail(id + " takes " + std::to_string(arity) + " argument" + (arity == 1 ? "" : "s"));
        }
        return n;
      }
      auto n = make(K::Name, at);
      const auto it = std::find(names_.begin(), names_.end(), id);
      n->name = static_cast<int>(it - names_.begin());
      if (it == names_.end()) names_.push_back(id);
      return n;
    }
    fail(std::string("unexpected '") + c + "'");
  }

  const std::string& t_;
  const std::string& option_;
  std::vector<std::string>& names_;
  std::size_t i_ = 0;
};

double eval_node(const RowExpr::Node& n, const double* v) {
  using K = RowExpr::Node::Kind;
  switch (n.kind) {
    case K::Number: return n.number;
    case K::Name: return v[n.name];
    case K::Word: return kNaN;  // bound before use
    case K::Negate: return -eval_node(*n.args[0], v);
    case K::Not: return truthy(eval_node(*n.args[0], v)) ? 0.0 : 1.0;
    case K::Call: {
      const double a = eval_node(*n.args[0], v);
      if (n.op == "abs") return std::abs(a);
      if (n.op == "sqrt") return std::sqrt(a);
      if (n.op == "exp") return std::exp(a);
      if (n.op == "log") return std::log(a);
      if (n.op == "isnan") return std::isnan(a) ? 1.0 : 0.0;
      const double b = eval_node(*n.args[1], v);
      if (std::isnan(a) || std::isnan(b)) return kNaN;
      return n.op == "min" ? std::min(a, b) : std::max(a, b);
    }
    case K::Binary: {
      const std::string& o = n.op;
      if (o == "and") return truthy(eval_node(*n.args[0], v)) && truthy(eval_node(*n.args[1], v)) ? 1.0 : 0.0;
      if (o == "or") return truthy(eval_node(*n.args[0], v)) || truthy(eval_node(*n.args[1], v)) ? 1.0 : 0.0;
      const double a = eval_node(*n.args[0], v), b = eval_node(*n.args[1], v);
      if (o == "+") return a + b;
      if (o == "-") return a - b;
      if (o == "*") return a * b;
      if (o == "/") return a / b;
      if (o == "^") return std::pow(a, b);
      if (o == "<") return a < b;
      if (o == "<=") return a <= b;
      if (o == ">") return a > b;
      if (o == ">=") return a >= b;
      if (o == "==") return a == b;
      if (o == "!=") return !std::isnan(a) && !std::isnan(b) && a != b;
      return kNaN;
    }
  }
  return kNaN;
}

}  // namespace

RowExpr::RowExpr(RowExpr&&) noexcept = default;
RowExpr& RowExpr::operator=(RowExpr&&) noexcept = default;
RowExpr::~RowExpr() = default;

RowExpr RowExpr::parse(const std::string& text, const std::string& option) {
  RowExpr e;
  e.text_ = text;
  e.option_ = option;
  if (text.find_first_not_of(" \t") == std::string::npos) throw InputError("", 0, option, "an empty expression");
  e.root_ = Parser(e.text_, option, e.names_).parse();
  return e;
}

bool RowExpr::is_name() const { return root_ && root_->kind == Node::Kind::Name; }

double RowExpr::eval(const double* values) const { return eval_node(*root_, values); }

void RowExpr::bind_words(WordValue word_value, const void* ctx) {
  auto fail = [&](const Node& n, const std::string& what) {
    throw InputError("", 0, option_, "'" + escaped_excerpt(text_, 120) + "', at character " + std::to_string(n.at + 1) + ": " + what);
  };
  auto walk = [&](auto&& self, Node& n) -> void {
    if (n.kind == Node::Kind::Word)
      fail(n, "\"" + n.word + "\" can only be compared with variant, status or a word choice (variant == \"indi\")");
    if (n.kind == Node::Kind::Binary && (n.op == "==" || n.op == "!=")) {
      for (int side = 0; side < 2; ++side) {
        Node& w = *n.args[static_cast<std::size_t>(side)];
        const Node& other = *n.args[static_cast<std::size_t>(1 - side)];
        if (w.kind != Node::Kind::Word) continue;
        if (other.kind != Node::Kind::Name) fail(w, "\"" + w.word + "\" can only be compared with a column (variant == \"indi\")");
        const std::string& column = names_[static_cast<std::size_t>(other.name)];
        const auto v = word_value(ctx, column, w.word);
        if (!v) fail(w, "\"" + w.word + "\" is not a value of " + column);
        w.kind = Node::Kind::Number;
        w.number = *v;
      }
    }
    for (auto& a : n.args) self(self, *a);
  };
  walk(walk, *root_);
}

// ---------------------------------------------------------------------------------------------
// The table of one file or of pooled replicates.

struct RunsTable::File {
  explicit File(const std::string& path) : r(path), predates(file_predates_added_metrics(r)) {}
  io::H5Reader r;
  bool predates;  ///< the previous build's file: the metrics added since read as NaN
};

namespace {
// Columns of strings (read with read_strings), and the names an expression may use besides /runs.
bool is_string_column(const std::string& c) { return c == "reason" || c == "status_name" || c == "variant_name"; }
const char* const kPseudo[] = {"failed", "file"};
}  // namespace

RunsTable::RunsTable(const std::vector<std::string>& files) : files_(files) {
  if (files.empty()) throw InputError("", 0, "file", "give the campaign output file");
  for (const auto& path : files) {
    open_.push_back(std::make_unique<File>(path));
    facts_.push_back(read_file_facts(open_.back()->r));
    if (validity_.empty()) validity_ = open_.back()->r.attribute_if("/", "validity").value_or("");
  }
  const FileFacts& a = facts_.front();
  for (std::size_t i = 1; i < files.size(); ++i) {
    const FileFacts& b = facts_[i];
    if (a.kind == FileFacts::Kind::Search || b.kind == FileFacts::Kind::Search)
      throw InputError(files[i], 0, "", "a search's rows cannot be pooled with another file's (they are no sample)");
    if (b.up_to_seed != a.up_to_seed)
      throw InputError(files[i], 0, "",
                       "is not the campaign of " + files[0] +
                           " up to its seed (its stored campaign, scenario, aircraft, k' table or metric schema differs); only "
                           "replicates of one campaign flown with different seeds are pooled");
    for (std::size_t j = 0; j < i; ++j)
      if (facts_[j].seed == b.seed && facts_[j].run_begin < b.run_end && b.run_begin < facts_[j].run_end)
        throw InputError(files[i], 0, "",
                         "holds runs of seed " + b.seed + " that " + files[j] + " holds too: the same runs would count twice");
  }
  long shift = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    row_begin_.push_back(rows_);
    rows_ += facts_[i].rows;
    // Shifted by whole campaigns, so a Saltelli design's A, B and AB rows keep their place in a block.
    run_shift_.push_back(shift);
    shift += facts_[i].runs;
  }
  run_end_ = shift;
  // The numeric columns: those of the first file that every file has.
  for (const auto& c : open_.front()->r.list(layout::kRuns)) {
    if (is_string_column(c)) continue;
    bool all = true;
    for (const auto& f : open_) all = all && f->r.has(layout::kRunsPrefix + c);
    if (all) columns_.push_back(c);
  }
  // A metric added since the previous build: a column of a previous build's file too, NaN (not
  // measured) in its rows (the files pooled are all of one build: their schema hashes are equal).
  for (const auto& m : metric_fields()) {
    bool all = true;
    for (const auto& f : open_) all = all && (f->predates || f->r.has(layout::kRunsPrefix + m.name));
    if (all && metric_added_since(m.name) && std::find(columns_.begin(), columns_.end(), m.name) == columns_.end()) columns_.push_back(m.name);
  }
  for (const char* p : kPseudo) columns_.push_back(p);
  columns_.push_back("variant_name");
  columns_.push_back("status_name");
}

RunsTable::~RunsTable() = default;

std::vector<std::string> RunsTable::column_words(const std::string& name) const {
  std::vector<std::string> words;
  if (!has_column(name) || !open_.front()->r.has(layout::kRunsPrefix + name)) return words;
  const auto e = open_.front()->r.attribute_if(layout::kRunsPrefix + name, "enum");
  if (!e) return words;
  for (const auto& item : io::split_list(*e)) {
    const std::size_t c = item.find(':');
    const auto i = io::parse_integer(item.substr(0, c == std::string::npos ? 0 : c));
    if (c == std::string::npos || !i || *i != static_cast<long long>(words.size())) return {};
    words.push_back(item.substr(c + 1));
  }
  return words;
}

std::string RunsTable::columns_text() const {
  std::string known;
  for (const auto& c : columns_) known += (known.empty() ? "" : ", ") + c;
  return known;
}

bool RunsTable::has_column(const std::string& name) const { return std::find(columns_.begin(), columns_.end(), name) != columns_.end(); }

std::size_t RunsTable::length(const std::string& column) const {
  if (column.rfind(layout::kRunsPrefix, 0) != 0) return 0;
  const std::string c = column.substr(layout::kRunsPrefix.size());
  if (has_column(c)) return rows_;
  // A column of some files only (or of none): the summary names it.
  return open_.front()->r.has(column) && open_.size() == 1 ? open_.front()->r.length(column) : 0;
}

long RunsTable::campaign_runs() const {
  long n = 0;
  for (const auto& x : facts_) n += x.runs;
  return n;
}

bool RunsTable::complete() const {
  return std::all_of(facts_.begin(), facts_.end(), [](const FileFacts& x) { return x.complete; });
}

SummaryRows RunsTable::rows_of() const {
  SummaryRows of;
  const FileFacts& x = facts_.front();
  if (x.kind == FileFacts::Kind::Search) of.of = SummaryRows::Of::Search;
  if (x.design == "saltelli") of = {SummaryRows::Of::Saltelli, saltelli_rows(x.keys.size())};
  return of;
}

void RunsTable::read(const std::string& column, std::size_t offset, std::size_t count, double* out) const {
  constexpr std::size_t kCacheColumns = 6, kCacheRows = std::size_t{1} << 20;  // at most 48 MiB
  if (rows_ > kCacheRows || offset + count > rows_) return read_uncached(column, offset, count, out);
  auto hit = std::find_if(cache_.begin(), cache_.end(), [&](const auto& e) { return e.first == column; });
  if (hit == cache_.end()) {
    std::vector<double> all(rows_);
    read_uncached(column, 0, rows_, all.data());
    if (cache_.size() == kCacheColumns) cache_.erase(cache_.begin());  // the least recently read
    cache_.emplace_back(column, std::move(all));
    hit = cache_.end() - 1;
  } else if (hit + 1 != cache_.end()) {
    std::rotate(hit, hit + 1, cache_.end());  // most recently read last
    hit = cache_.end() - 1;
  }
  std::copy(hit->second.begin() + static_cast<std::ptrdiff_t>(offset), hit->second.begin() + static_cast<std::ptrdiff_t>(offset + count), out);
}

void RunsTable::read_uncached(const std::string& column, std::size_t offset, std::size_t count, double* out) const {
  std::string c = column.substr(column.rfind(layout::kRunsPrefix, 0) == 0 ? layout::kRunsPrefix.size() : 0);
  if (c == "variant_name") c = "variant";
  if (c == "status_name") c = "status";
  for (std::size_t f = 0; f < open_.size() && count > 0; ++f) {
    const std::size_t b = row_begin_[f], e = b + facts_[f].rows;
    if (offset >= e) continue;
    const std::size_t m = std::min(count, e - offset), local = offset - b;
    if (c == "file") {
      std::fill(out, out + m, static_cast<double>(f));
    } else if (c == "failed") {
      open_[f]->r.read_doubles(layout::kStatus, local, m, out);
      for (std::size_t i = 0; i < m; ++i) {
        const double s = out[i];
        out[i] = s >= 0 && s < sim::kRunStatusCount && s == std::floor(s) ? (sim::is_failure(static_cast<sim::RunStatus>(static_cast<int>(s))) ? 1.0 : 0.0) : kNaN;
      }
    } else if (open_[f]->predates && metric_added_since(c)) {
      std::fill(out, out + m, kNaN);
    } else {
      open_[f]->r.read_doubles(layout::kRunsPrefix + c, local, m, out);
      if (c == "run")
        for (std::size_t i = 0; i < m; ++i) out[i] += static_cast<double>(run_shift_[f]);
    }
    out += m, offset += m, count -= m;
  }
}

std::vector<std::string> RunsTable::read_strings(const std::string& column, std::size_t offset, std::size_t count) const {
  std::vector<std::string> out;
  for (std::size_t f = 0; f < open_.size() && count > 0; ++f) {
    const std::size_t b = row_begin_[f], e = b + facts_[f].rows;
    if (offset >= e) continue;
    const std::size_t m = std::min(count, e - offset);
    auto part = open_[f]->r.read_strings(layout::kRunsPrefix + column, offset - b, m);
    out.insert(out.end(), part.begin(), part.end());
    offset += m, count -= m;
  }
  return out;
}

namespace {
std::optional<double> word_value(const void* ctx, const std::string& column, const std::string& word) {
  const auto& t = *static_cast<const RunsTable*>(ctx);
  if (column == "variant" || column == "variant_name") {
    const auto& v = t.variants();
    const auto it = std::find(v.begin(), v.end(), word);
    if (it != v.end()) return static_cast<double>(it - v.begin());
  }
  if (column == "status" || column == "status_name")
    for (int s = 0; s < sim::kRunStatusCount; ++s)
      if (word == sim::status_name(static_cast<sim::RunStatus>(s))) return static_cast<double>(s);
  // A word choice's column (a fault mode): its words by their index.
  const auto words = t.column_words(column);
  const auto it = std::find(words.begin(), words.end(), word);
  if (it != words.end()) return static_cast<double>(it - words.begin());
  return std::nullopt;
}
}  // namespace

void RunsTable::check(RowExpr& e, const std::string& option) const {
  for (const auto& n : e.names())
    if (!has_column(n))
      throw InputError("", 0, option, "no column '" + n + "' in /runs of " + files_.front() + " (its columns: " + columns_text() + ")");
  e.bind_words(&word_value, this);
}

void RunsTable::eval(const RowExpr& e, std::size_t offset, std::size_t count, double* out) const {
  const std::size_t k = e.names().size();
  std::vector<double> cols(k * kBlock), row(k);
  for (std::size_t b0 = 0; b0 < count; b0 += kBlock) {
    const std::size_t m = std::min(kBlock, count - b0);
    for (std::size_t j = 0; j < k; ++j) read(e.names()[j], offset + b0, m, cols.data() + j * kBlock);
    for (std::size_t i = 0; i < m; ++i) {
      for (std::size_t j = 0; j < k; ++j) row[j] = cols[j * kBlock + i];
      out[b0 + i] = e.eval(row.data());
    }
  }
}

void RowSubset::read(const std::string& column, std::size_t offset, std::size_t count, double* out) const {
  std::vector<double> buf;
  std::size_t i = offset;
  const std::size_t end = offset + count;
  while (i < end) {
    const std::size_t first = rows_[i];
    std::size_t j = i;
    while (j < end && rows_[j] - first < kSpan) ++j;
    buf.resize(rows_[j - 1] - first + 1);
    t_.read(column, first, buf.size(), buf.data());
    for (std::size_t r = i; r < j; ++r) out[r - offset] = buf[rows_[r] - first];
    i = j;
  }
}

// ---------------------------------------------------------------------------------------------
// summary --where --by --quantiles

namespace {

std::vector<double> evaluate_all(const RunsTable& t, const RowExpr& e) {
  std::vector<double> v(t.rows());
  t.eval(e, 0, t.rows(), v.data());
  return v;
}

// "EXPR:BINS" -> EXPR and BINS when what follows the last ':' is a count or a list of edges.
std::pair<std::string, std::string> split_bins(const std::string& by) {
  const std::size_t c = by.rfind(':');
  if (c == std::string::npos) return {by, ""};
  const std::string tail = by.substr(c + 1);
  for (const auto& item : io::split_list(tail))
    if (!io::parse_number(item)) return {by, ""};
  return {by.substr(0, c), tail};
}

long distinct_runs(const RowColumns& rows) {
  long n = 0;
  double prev = kNaN;
  std::vector<double> run(kBlock);
  for (std::size_t b0 = 0; b0 < rows.rows(); b0 += kBlock) {
    const std::size_t m = std::min(kBlock, rows.rows() - b0);
    rows.read(layout::kRun, b0, m, run.data());
    for (std::size_t i = 0; i < m; ++i) {
      if (run[i] != prev) ++n;
      prev = run[i];
    }
  }
  return n;
}

}  // namespace

namespace {

// One --by: each selected row's group (an index into labels; -1 for none), the groups' labels and
// edges, in the order they are reported.
struct Grouping {
  std::vector<long> group;  ///< per selected row
  std::vector<std::string> labels;
  std::vector<double> low, high;
  std::size_t add(std::string label, double lo, double hi) {
    labels.push_back(std::move(label));
    low.push_back(lo), high.push_back(hi);
    return labels.size() - 1;
  }
};

Grouping group_rows(const RunsTable& t, const std::vector<std::size_t>& rows, const std::string& spec) {
  Grouping gr;
  gr.group.assign(rows.size(), -1);
  const auto [expr, bins] = split_bins(spec);
  RowExpr by = RowExpr::parse(expr, "--by");
  t.check(by, "--by");
  const auto all = evaluate_all(t, by);
  std::vector<double> x;
  for (std::size_t i : rows) x.push_back(all[i]);
  bool any_nan = false;
  for (double v : x) any_nan = any_nan || std::isnan(v);
  if (!bins.empty()) {
    std::vector<double> edges;
    const auto items = io::split_list(bins);
    if (items.size() == 1) {
      const auto n = io::parse_integer(items[0]);
      if (!n || *n < 1 || *n > 1000) throw InputError("", 0, "--by", "'" + bins + "': give a number of bins from 1 to 1000, or their edges a,b,c");
      double lo = std::numeric_limits<double>::infinity(), hi = -lo;
      for (double v : x)
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
      if (!(lo <= hi)) throw InputError("", 0, "--by", "'" + expr + "' has no finite value in the rows selected: no bins can span it");
      // A constant value: one bin holds it.
      const long long bins_n = lo == hi ? 1 : *n;
      for (long long k = 0; k <= bins_n; ++k) edges.push_back(lo + (hi - lo) * static_cast<double>(k) / static_cast<double>(bins_n));
      edges.back() = hi;
    } else {
      for (const auto& s : items) edges.push_back(*io::parse_number(s));
      for (std::size_t k = 1; k < edges.size(); ++k)
        if (!(edges[k] > edges[k - 1])) throw InputError("", 0, "--by", "'" + bins + "': the edges must increase");
    }
    // Bins [e_k, e_k+1), the last closed; values outside the edges in groups of their own.
    const std::size_t nb = edges.empty() ? 0 : edges.size() - 1;
    bool below = false, above = false;
    for (double v : x) below = below || v < edges.front(), above = above || v > edges.back();
    const double inf = std::numeric_limits<double>::infinity();
    const long g_below = below ? static_cast<long>(gr.add(expr + " < " + num_text(edges.front()), -inf, edges.front())) : -1;
    const long g0 = static_cast<long>(gr.labels.size());
    for (std::size_t k = 0; k < nb; ++k)
      gr.add(expr + " in [" + num_text(edges[k]) + ", " + num_text(edges[k + 1]) + (k + 1 == nb ? "]" : ")"), edges[k], edges[k + 1]);
    const long g_above = above ? static_cast<long>(gr.add(expr + " > " + num_text(edges.back()), edges.back(), inf)) : -1;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const double v = x[i];
      if (std::isnan(v)) continue;
      if (v < edges.front()) gr.group[i] = g_below;
      else if (v > edges.back()) gr.group[i] = g_above;
      else {
        std::size_t k = static_cast<std::size_t>(std::upper_bound(edges.begin(), edges.end(), v) - edges.begin());
        k = std::min(k == 0 ? 0 : k - 1, nb - 1);
        gr.group[i] = g0 + static_cast<long>(k);
      }
    }
  } else {
    std::set<double> values;
    for (double v : x)
      if (!std::isnan(v)) values.insert(v);
    if (values.size() > kMaxDistinct)
      throw InputError("", 0, "--by", "'" + expr + "' takes " + std::to_string(values.size()) + " values: give bins, " + expr + ":N or " +
                                          expr + ":a,b,c");
    const auto words = by.is_name() ? t.column_words(expr) : std::vector<std::string>{};
    std::map<double, long> index;
    for (double v : values) {
      std::string shown = num_text(v);
      if (by.is_name() && (expr == "variant" || expr == "variant_name") && v >= 0 && v < static_cast<double>(t.variants().size()))
        shown = t.variants()[static_cast<std::size_t>(v)];
      if (by.is_name() && (expr == "status" || expr == "status_name") && v >= 0 && v < sim::kRunStatusCount)
        shown = sim::status_name(static_cast<sim::RunStatus>(static_cast<int>(v)));
      if (v >= 0 && v < static_cast<double>(words.size()) && v == std::floor(v)) shown = words[static_cast<std::size_t>(v)];
      index[v] = static_cast<long>(gr.add(expr + " = " + shown, v, v));
    }
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (!std::isnan(x[i])) gr.group[i] = index.at(x[i]);
  }
  if (any_nan) {
    const long g = static_cast<long>(gr.add(expr + " is NaN", kNaN, kNaN));
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (std::isnan(x[i])) gr.group[i] = g;
  }
  return gr;
}

// The query on a table already open (q.files name it in the labels).
QueryResult query_on(const RunsTable& t, const SummaryQuery& q) {
  for (double l : q.levels)
    if (!(l > 0 && l < 1)) throw InputError("", 0, "--quantiles", "a level " + num_text(l * 100) + " % is not inside (0, 100) %");
  QueryResult r;
  std::vector<std::size_t> rows;
  if (!q.where.empty()) {
    RowExpr w = RowExpr::parse(q.where, "--where");
    t.check(w, "--where");
    const auto v = evaluate_all(t, w);
    for (std::size_t i = 0; i < v.size(); ++i)
      if (truthy(v[i])) rows.push_back(i);
    r.selection = "rows where " + q.where;
  } else {
    rows.resize(t.rows());
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = i;
    r.selection = "every row";
  }
  std::string files_label;
  for (const auto& f : q.files) files_label += (files_label.empty() ? "" : ", ") + f;
  auto summarize_rows = [&](std::vector<std::size_t> sel, std::string label, double low, double high) {
    SummaryGroup g;
    g.label = std::move(label);
    g.low = low, g.high = high;
    const RowSubset sub(t, std::move(sel));
    g.summary = summarize(sub, t.variants(), t.complete(), 0, t.run_end(), files_label, t.rows_of(), q.levels);
    g.summary.selection = r.selection + (g.label.empty() ? "" : ", " + g.label);
    g.summary.runs = distinct_runs(sub);
    g.summary.campaign_runs = t.campaign_runs();
    g.summary.validity = t.validity();
    g.summary.kind = q.files.size() == 1 ? t.facts().front().describe()
                                         : std::to_string(q.files.size()) + " files of one " + t.facts().front().design +
                                               " campaign (replicates or disjoint runs), pooled";
    r.groups.push_back(std::move(g));
  };
  if (rows.empty()) return r;  // no group: "no row matches"
  if (q.by.empty()) {
    summarize_rows(rows, "", kNaN, kNaN);
    return r;
  }
  std::vector<Grouping> gs;
  for (const auto& spec : q.by) gs.push_back(group_rows(t, rows, spec));
  if (gs.size() == 1) {
    const Grouping& g = gs.front();
    std::vector<std::vector<std::size_t>> sel(g.labels.size());
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (g.group[i] >= 0) sel[static_cast<std::size_t>(g.group[i])].push_back(rows[i]);
    for (std::size_t k = 0; k < sel.size(); ++k) summarize_rows(std::move(sel[k]), g.labels[k], g.low[k], g.high[k]);  // an empty bin too
    return r;
  }
  // Several --by: one group per combination of their groups that holds rows, in the order of the
  // first, then the second, ...; a combination with no row is not reported.
  std::map<std::vector<long>, std::vector<std::size_t>> combos;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    std::vector<long> key;
    for (const auto& g : gs) key.push_back(g.group[i]);
    if (std::find(key.begin(), key.end(), -1L) == key.end()) combos[key].push_back(rows[i]);
  }
  if (combos.size() > kMaxCombinations)
    throw InputError("", 0, "--by", "the " + std::to_string(gs.size()) + " --by hold " + std::to_string(combos.size()) +
                                        " combinations with rows: give fewer keys or coarser bins (at most " + std::to_string(kMaxCombinations) + ")");
  for (auto& [key, sel] : combos) {
    std::string label;
    for (std::size_t k = 0; k < key.size(); ++k) label += (k ? ", " : "") + gs[k].labels[static_cast<std::size_t>(key[k])];
    summarize_rows(std::move(sel), label, kNaN, kNaN);
  }
  return r;
}

}  // namespace

QueryResult query_summary(const SummaryQuery& q) {
  const RunsTable t(q.files);
  return query_on(t, q);
}

std::string format_query(const QueryResult& r, bool json) {
  if (json) {
    std::string gs;
    for (const auto& g : r.groups) {
      std::string s = format_summary(g.summary, true);
      while (!s.empty() && s.back() == '\n') s.pop_back();
      JsonObject j;
      j.str("label", g.label).num("low", g.low).num("high", g.high).raw("summary", s);
      gs += (gs.empty() ? "" : ", ") + j.str();
    }
    JsonObject top;
    top.str("selection", r.selection).raw("groups", "[" + gs + "]");
    return top.str() + "\n";
  }
  std::string o;
  if (r.groups.empty()) return r.selection + ": no row matches, so there is nothing to summarise\n";
  const bool several = r.groups.size() > 1 || !r.groups.front().label.empty();
  for (std::size_t i = 0; i < r.groups.size(); ++i) {
    if (several) o += std::string(i ? "\n" : "") + "=== " + r.groups[i].label + " ===\n";
    o += format_summary(r.groups[i].summary, false);
  }
  return o;
}

std::string format_rate_table(const QueryResult& r, const std::string& title) {
  if (r.groups.empty()) return "";
  const auto& variants = r.groups.front().summary.variants;
  std::size_t w = 5;
  for (const auto& g : r.groups) w = std::max(w, g.label.size());
  char b[256];
  std::string o = title + "\n";
  int cw = 22;  // "100.0 % [ 54.1, 100.0]"
  for (const auto& v : variants) cw = std::max(cw, static_cast<int>(v.variant.size()));
  const auto padded = [&](const std::string& s) { return s + std::string(w - s.size(), ' '); };  // labels may be long
  std::string line = "  " + padded("group") + "   runs";
  for (const auto& v : variants) {
    std::snprintf(b, sizeof b, "  %-*s", cw, v.variant.c_str());
    line += b;
  }
  while (!line.empty() && line.back() == ' ') line.pop_back();
  o += line + "\n";
  for (const auto& g : r.groups) {
    std::snprintf(b, sizeof b, " %6ld", g.summary.runs);
    line = "  " + padded(g.label) + b;
    for (const auto& v : g.summary.variants) {
      char rate[64];
      if (v.runs - v.invalid <= 0) std::snprintf(rate, sizeof rate, "no run flown");
      else std::snprintf(rate, sizeof rate, "%5.1f %% [%4.1f, %5.1f]", 100 * v.failure_rate, 100 * v.ci_low, 100 * v.ci_high);
      std::snprintf(b, sizeof b, "  %-*s", cw, rate);
      line += b;
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    o += line + "\n";
  }
  std::string pairs;
  for (const auto& g : r.groups)
    for (const auto& pc : g.summary.pairs)
      if (pc.mcnemar_p_holm < 0.05) {
        const bool a_worse = pc.a_fail_b_ok > pc.b_fail_a_ok;
        std::snprintf(b, sizeof b, " fails %ld runs %s flies, %ld the other way (Holm p %.2g)\n", a_worse ? pc.a_fail_b_ok : pc.b_fail_a_ok,
                      (a_worse ? pc.b : pc.a).c_str(), a_worse ? pc.b_fail_a_ok : pc.a_fail_b_ok, pc.mcnemar_p_holm);
        pairs += "    " + g.label + ": " + (a_worse ? pc.a : pc.b) + b;
      }
  if (variants.size() > 1)
    o += pairs.empty() ? "  no pair of laws differs in any group (McNemar, Holm p < 0.05 within the group)\n"
                       : "  pairs that differ (McNemar on the paired runs, Holm p < 0.05 within the group):\n" + pairs;
  return o;
}

std::string format_mode_tables(const std::string& file) {
  const RunsTable t({file});
  if (t.rows_of().of == SummaryRows::Of::Search || t.rows() == 0) return "";
  std::vector<std::string> keys;
  for (const auto& d : t.facts().front().keys) {
    const bool mode = d.size() > 5 && d.compare(0, 7, "faults.") == 0 && d.compare(d.size() - 5, 5, ".mode") == 0;
    if (mode && !t.column_words(d).empty()) keys.push_back(d);
  }
  if (keys.empty()) return "";
  std::string o = "\nBy fault mode (ftcmc summary FILE --by KEY gives each group's full summary and every pair's test)\n";
  for (const auto& k : keys) {
    SummaryQuery q;
    q.files = {file};
    q.by = {k};
    o += "\n" + format_rate_table(query_on(t, q), "by " + k + ": failure rate [95 % CI]");
  }
  if (keys.size() >= 2) {
    // Counted first: only a table of a few combinations is summarised.
    std::vector<std::size_t> all(t.rows());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    std::vector<Grouping> gs;
    for (const auto& k : keys) gs.push_back(group_rows(t, all, k));
    std::set<std::vector<long>> combos;
    for (std::size_t i = 0; i < all.size(); ++i) {
      std::vector<long> key;
      for (const auto& g : gs) key.push_back(g.group[i]);
      combos.insert(std::move(key));
    }
    if (combos.size() <= 12) {
      SummaryQuery q;
      q.files = {file};
      q.by = keys;
      o += "\n" + format_rate_table(query_on(t, q), "by combination of the modes: failure rate [95 % CI]");
    } else {
      o += "\nby combination of the modes: not shown, " + std::to_string(combos.size()) +
           " combinations hold rows (more than 12): ask for two with --by A --by B\n";
    }
  }
  return o;
}

// ---------------------------------------------------------------------------------------------
// ftcmc runs

std::string list_runs(const RunsQuery& q, long* matched) {
  RunsTable t(q.files);
  const std::size_t n = t.rows();
  std::vector<char> keep(n, 1);
  if (!q.where.empty()) {
    RowExpr w = RowExpr::parse(q.where, "--where");
    t.check(w, "--where");
    const auto v = evaluate_all(t, w);
    for (std::size_t i = 0; i < n; ++i) keep[i] = truthy(v[i]);
  }
  std::vector<double> run(n), var(n), failed(n), file(n), status(n);
  t.read(layout::kStatus, 0, n, status.data());
  t.read(layout::kRun, 0, n, run.data());
  t.read(layout::kVariant, 0, n, var.data());
  t.read("/runs/failed", 0, n, failed.data());
  t.read("/runs/file", 0, n, file.data());
  if (!q.discordant.empty()) {
    if (q.discordant.size() != 2 || q.discordant[0] == q.discordant[1])
      throw InputError("", 0, "--discordant", "give two different variants, A,B");
    double ab[2];
    for (int k = 0; k < 2; ++k) {
      const auto v = word_value(&t, "variant", q.discordant[static_cast<std::size_t>(k)]);
      if (!v) throw InputError("", 0, "--discordant", "'" + q.discordant[static_cast<std::size_t>(k)] + "' is not a variant of the file");
      ab[k] = *v;
    }
    // The rows of a run are adjacent: a run is discordant when A's and B's rows both pass --where,
    // both were flown (not invalid_input) and exactly one of them failed; then both rows are listed.
    // As in summary's McNemar counts, a Saltelli file's AB rows are no pairs of the design.
    const SummaryRows of = t.rows_of();
    const bool ab_only = of.of == SummaryRows::Of::Saltelli && of.rows_per_base > 2;
    const double invalid = static_cast<double>(sim::RunStatus::InvalidInput);
    std::vector<char> out(n, 0);
    for (std::size_t i = 0; i < n;) {
      std::size_t j = i;
      long ra = -1, rb = -1;
      while (j < n && run[j] == run[i]) {
        if (var[j] == ab[0]) ra = static_cast<long>(j);
        if (var[j] == ab[1]) rb = static_cast<long>(j);
        ++j;
      }
      const bool design_point = !ab_only || static_cast<long>(run[i]) % static_cast<long>(of.rows_per_base) <= 1;
      if (ra >= 0 && rb >= 0 && design_point && keep[static_cast<std::size_t>(ra)] && keep[static_cast<std::size_t>(rb)] &&
          status[static_cast<std::size_t>(ra)] != invalid && status[static_cast<std::size_t>(rb)] != invalid &&
          failed[static_cast<std::size_t>(ra)] != failed[static_cast<std::size_t>(rb)])
        out[static_cast<std::size_t>(ra)] = out[static_cast<std::size_t>(rb)] = 1;
      i = j;
    }
    keep.swap(out);
  }
  // Columns: the file's own run index (what replay takes), and file where several are pooled.
  std::vector<std::string> cols = q.columns;
  if (cols.empty()) {
    if (q.files.size() > 1) cols.push_back("file");
    for (const char* c : {"run", "variant_name", "status_name", "t_fail", "safety_margin"}) cols.push_back(c);
    for (const auto& k : t.facts().front().keys) cols.push_back(k);
    cols.push_back("reason");
  }
  for (const auto& c : cols)
    if (!t.has_column(c) && c != "reason")
      throw InputError("", 0, "--columns", "no column '" + c + "' in /runs (its columns: " + t.columns_text() + ", reason)");
  std::vector<std::size_t> sel;
  for (std::size_t i = 0; i < n; ++i)
    if (keep[i]) sel.push_back(i);
  if (matched) *matched = static_cast<long>(sel.size());
  if (q.limit >= 0 && sel.size() > static_cast<std::size_t>(q.limit)) sel.resize(static_cast<std::size_t>(q.limit));

  // The cells, as text: numbers exact (%.17g) in CSV and JSON, 6 digits in the table.
  const bool exact = q.format != RunsQuery::Format::Table;
  std::vector<std::vector<std::string>> cells(sel.size(), std::vector<std::string>(cols.size()));
  std::vector<std::vector<double>> numbers(sel.size(), std::vector<double>(cols.size(), kNaN));
  std::vector<bool> is_text(cols.size(), false);
  const RowSubset sub(t, sel);
  std::vector<double> vals(sel.size());
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const std::string& name = cols[c];
    is_text[c] = is_string_column(name);
    if (is_text[c]) {
      for (std::size_t r = 0; r < sel.size(); ++r) cells[r][c] = t.read_strings(name, sel[r], 1).front();
      continue;
    }
    if (!sel.empty()) sub.read(layout::kRunsPrefix + name, 0, sel.size(), vals.data());
    for (std::size_t r = 0; r < sel.size(); ++r) {
      double v = vals[r];
      // The file's own run index (the pooled table shifted it past the previous files' runs).
      if (name == "run")
        for (std::size_t f = 0; f < static_cast<std::size_t>(file[sel[r]]); ++f) v -= static_cast<double>(t.facts()[f].runs);
      char b[40];
      if (std::isnan(v)) std::snprintf(b, sizeof b, exact ? "NaN" : "nan");
      else std::snprintf(b, sizeof b, exact ? "%.17g" : "%.6g", v);
      cells[r][c] = b;
      numbers[r][c] = v;
    }
  }
  std::ostringstream o;
  if (q.format == RunsQuery::Format::Json) {
    o << "[";
    for (std::size_t r = 0; r < sel.size(); ++r) {
      JsonObject j;
      for (std::size_t c = 0; c < cols.size(); ++c) {
        if (is_text[c]) j.str(cols[c], cells[r][c]);
        else j.num(cols[c], numbers[r][c]);
      }
      o << (r ? ",\n " : "") << j.str();
    }
    o << "]\n";
    return o.str();
  }
  if (q.format == RunsQuery::Format::Csv) {
    auto quoted = [](const std::string& s) {
      if (s.find_first_of(",\"\n") == std::string::npos) return s;
      std::string out = "\"";
      for (char ch : s) out += ch == '"' ? std::string("\"\"") : std::string(1, ch);
      return out + "\"";
    };
    for (std::size_t c = 0; c < cols.size(); ++c) o << (c ? "," : "") << quoted(cols[c]);
    o << "\n";
    for (const auto& row : cells) {
      for (std::size_t c = 0; c < cols.size(); ++c) o << (c ? "," : "") << quoted(row[c]);
      o << "\n";
    }
    return o.str();
  }
  std::vector<std::size_t> w(cols.size());
  for (std::size_t c = 0; c < cols.size(); ++c) {
    w[c] = cols[c].size();
    for (const auto& row : cells) w[c] = std::max(w[c], row[c].size());
  }
  for (std::size_t c = 0; c < cols.size(); ++c) {
    const bool last = c + 1 == cols.size();
    o << (c ? "  " : "") << (is_text[c] ? std::string(cols[c]) + (last ? "" : std::string(w[c] - cols[c].size(), ' '))
                                        : std::string(w[c] - cols[c].size(), ' ') + cols[c]);
  }
  o << "\n";
  for (const auto& row : cells) {
    for (std::size_t c = 0; c < cols.size(); ++c) {
      const bool last = c + 1 == cols.size();
      o << (c ? "  " : "") << (is_text[c] ? row[c] + (last ? "" : std::string(w[c] - row[c].size(), ' ')) : std::string(w[c] - row[c].size(), ' ') + row[c]);
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace ftcmc::campaign
