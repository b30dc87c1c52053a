#include "io/ini.h"

#include <boost/program_options/parsers.hpp>
#include <charconv>
#include <cmath>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "util/error.h"
#include "util/units.h"

namespace ftcmc::io {

namespace po = boost::program_options;

namespace {

// A key is section.name of letters, digits, '_' and '-' (dots between words): what effective_text()
// writes back as "[section]" and "name = value" and reads back as the same key.
void check_key(const std::string& key, const std::string& origin, int line) {
  const auto word = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'; };
  bool ok = !key.empty() && key.front() != '.' && key.back() != '.';
  for (std::size_t i = 0; ok && i < key.size(); ++i) ok = word(key[i]) || (key[i] == '.' && key[i + 1] != '.');
  if (!ok) throw InputError(origin, line, escaped_excerpt(key), "a key is section.name, of letters, digits, '_' and '-'");
}

struct ScannedKey {
  std::string key;
  int line;
};

// Own pass over the text for what Boost's parser does not report: line numbers and syntax errors
// with their line. Mirrors Boost's rules: '#' starts a comment anywhere, "[section]" prefixes keys.
std::vector<ScannedKey> scan_lines(const std::string& text, const std::string& name) {
  std::vector<ScannedKey> keys;
  std::istringstream in(text);
  std::string raw, section;
  int line = 0;
  while (std::getline(in, raw)) {
    ++line;
    for (char ch : raw) {
      const auto c = static_cast<unsigned char>(ch);
      if ((c < 0x20 && c != '\t' && c != '\r') || c == 0x7f)
        throw InputError(name, line, "", "control character in the text (not an INI file?): '" + escaped_excerpt(raw) + "'");
    }
    std::string s = raw;
    if (const auto h = s.find('#'); h != std::string::npos) s.resize(h);
    s = trim(s);
    if (s.empty()) continue;
    if (s.front() == '[') {
      if (s.back() != ']' || s.size() < 3) throw InputError(name, line, "", "malformed section header '" + escaped_excerpt(s) + "'");
      section = trim(s.substr(1, s.size() - 2));
      continue;
    }
    const auto eq = s.find('=');
    if (eq == std::string::npos) throw InputError(name, line, "", "expected 'key = value', got '" + escaped_excerpt(s) + "'");
    const std::string k = trim(s.substr(0, eq));
    if (k.empty()) throw InputError(name, line, "", "missing key before '='");
    const std::string full = section.empty() ? k : section + "." + k;
    check_key(full, name, line);
    keys.push_back({full, line});
  }
  return keys;
}

}  // namespace

IniDoc IniDoc::parse_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path, 0, "", "is a folder, not a file");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path, 0, "", "cannot open file");
  std::string text(kMaxIniBytes + 1, '\0');
  f.read(text.data(), static_cast<std::streamsize>(text.size()));
  text.resize(static_cast<std::size_t>(f.gcount()));
  if (text.size() > kMaxIniBytes)
    throw InputError(path, 0, "", "larger than " + std::to_string(kMaxIniBytes >> 20) + " MiB: not a configuration file");
  return parse_string(text, path);
}

IniDoc IniDoc::parse_string(const std::string& text, const std::string& name) {
  IniDoc doc;
  doc.name_ = name;
  doc.text_ = text;
  const std::vector<ScannedKey> scanned = scan_lines(text, name);

  std::istringstream in(text);
  po::parsed_options parsed(nullptr);
  try {
    parsed = po::parse_config_file(in, po::options_description(), /*allow_unregistered=*/true);
  } catch (const po::error& e) {
    throw InputError(name, 0, "", escaped_excerpt(e.what(), 200));
  }
  if (parsed.options.size() != scanned.size())
    throw InputError(name, 0, "", "internal: config parser and line scanner disagree on the key count");

  std::map<std::string, int> first_line;
  for (std::size_t i = 0; i < parsed.options.size(); ++i) {
    const auto& o = parsed.options[i];
    const ScannedKey& sk = scanned[i];
    if (o.string_key != sk.key)
      throw InputError(name, sk.line, sk.key, "internal: config parser read key '" + o.string_key + "'");
    if (auto [it, fresh] = first_line.emplace(sk.key, sk.line); !fresh)
      throw InputError(name, sk.line, sk.key, "duplicate key (first set on line " + std::to_string(it->second) + ")");
    doc.entries_.push_back({sk.key, o.value.empty() ? std::string() : trim(o.value.front()), name, sk.line});
  }
  return doc;
}

const IniEntry* IniDoc::find(const std::string& key) const {
  for (const auto& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}

std::string IniDoc::effective_text() const {
  std::string out, section = "\x01";
  std::vector<const IniEntry*> sorted;
  for (const auto& e : entries_)
    if (e.key.find('.') == std::string::npos) out += e.key + " = " + e.value + "\n";
  for (const auto& e : entries_)
    if (e.key.find('.') != std::string::npos) sorted.push_back(&e);
  std::stable_sort(sorted.begin(), sorted.end(), [](const IniEntry* a, const IniEntry* b) {
    return a->key.substr(0, a->key.find('.')) < b->key.substr(0, b->key.find('.'));
  });
  for (const IniEntry* e : sorted) {
    const std::string sec = e->key.substr(0, e->key.find('.'));
    if (sec != section) out += "\n[" + (section = sec) + "]\n";
    out += e->key.substr(sec.size() + 1) + " = " + e->value + "\n";
  }
  return out;
}

void IniDoc::set(const std::string& key, const std::string& value, const std::string& origin, int line) {
  check_assignment(key, value, origin, line);
  for (auto& e : entries_)
    if (e.key == key) {
      e.value = trim(value);
      e.origin = origin;
      e.line = line;
      return;
    }
  entries_.push_back({key, trim(value), origin, line});
}

void check_assignment(const std::string& key, const std::string& value, const std::string& origin, int line) {
  check_key(key, origin, line);
  for (char ch : value) {
    const auto c = static_cast<unsigned char>(ch);
    if (c < 0x20 || c == 0x7f)
      throw InputError(origin, line, key, "control character in the value: '" + escaped_excerpt(value) + "'");
    if (c == '#') throw InputError(origin, line, key, "'#' in a value would start a comment in the stored campaign text");
  }
}

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::pair<std::string, std::string> split_assignment(const std::string& kv) {
  const auto eq = kv.find('=');
  if (eq == std::string::npos || trim(kv.substr(0, eq)).empty())
    throw InputError("--set", 0, escaped_excerpt(kv), "expected key=value");
  std::pair<std::string, std::string> out{trim(kv.substr(0, eq)), kv.substr(eq + 1)};
  check_assignment(out.first, out.second, "--set", 0);
  out.second = trim(out.second);
  return out;
}

std::optional<double> parse_number(const std::string& text) {
  std::string s = trim(text);
  double scale = 1.0;
  if (s.size() > 5 && s.rfind("deg(", 0) == 0 && s.back() == ')') {
    s = trim(s.substr(4, s.size() - 5));
    scale = units::kRadPerDeg;
  }
  if (s.empty()) return std::nullopt;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  double v = 0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e || !std::isfinite(v)) return std::nullopt;
  return v * scale;
}

std::optional<long long> parse_integer(const std::string& text) {
  const std::string s = trim(text);
  if (s.empty()) return std::nullopt;
  const char* b = s.data();
  const char* e = b + s.size();
  if (*b == '+') ++b;
  long long v = 0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec == std::errc() && r.ptr == e) return v;
  if (r.ec == std::errc::result_out_of_range) return std::nullopt;
  const auto d = parse_number(s);
  constexpr double kExact = 9007199254740992.0;  // 2^53: every whole double below it is exact
  if (!d || *d != std::floor(*d) || std::abs(*d) >= kExact || s.rfind("deg(", 0) == 0) return std::nullopt;
  return static_cast<long long>(*d);
}

const IniEntry& IniReader::require(const std::string& key) {
  const IniEntry* e = doc_.find(key);
  asked_.insert(key);
  if (!e) throw InputError(doc_.name(), 0, key, "missing required key");
  used_.insert(key);
  return *e;
}

KeyValue IniReader::value(const std::string& key) { return KeyValue(require(key)); }

std::vector<std::string> IniReader::keys_under(const std::string& prefix) const {
  std::vector<std::string> out;
  for (const auto& e : doc_.entries())
    if (e.key.rfind(prefix, 0) == 0) out.push_back(e.key);
  return out;
}

void IniReader::fail(const std::string& key, const std::string& message) const {
  const IniEntry* e = doc_.find(key);
  if (e) throw InputError(e->origin, e->line, key, message);
  throw InputError(doc_.name(), 0, key, message);
}

std::string format_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

// ---- one value ------------------------------------------------------------------------------

KeyValue::KeyValue(const IniEntry& e) : key_(e.key), text_(e.value), origin_(e.origin), line_(e.line) {}

KeyValue::KeyValue(std::string key, double number) : key_(std::move(key)), has_number_(true), number_(number) {
  char b[32];
  std::snprintf(b, sizeof b, "%.17g", number);
  text_ = b;
}

KeyValue::KeyValue(std::string key, std::string word) : key_(std::move(key)), text_(std::move(word)) {}

void KeyValue::fail(const std::string& message) const { throw InputError(origin_, line_, key_, message); }

double KeyValue::number() const {
  if (has_number_) {
    if (!std::isfinite(number_)) fail("not a number: '" + text_ + "'");
    return number_;
  }
  const auto v = parse_number(text_);
  if (!v) fail("not a number: '" + escaped_excerpt(text_) + "'");
  return *v;
}

double KeyValue::number_in(double lo, double hi) const {
  const double v = number();
  if (!(v >= lo && v <= hi)) fail("must be in [" + format_number(lo) + ", " + format_number(hi) + "], got " + format_number(v));
  return v;
}

double KeyValue::positive_upto(double hi) const {
  const double v = number();
  if (!(v > 0)) fail("must be > 0");
  if (v > hi) fail("must be at most " + format_number(hi) + ", got " + format_number(v));
  return v;
}

long long KeyValue::integer(long long lo, long long hi) const {
  std::optional<long long> v;
  if (has_number_) {
    constexpr double kExact = 9007199254740992.0;  // 2^53: every whole double below it is exact
    if (number_ == std::floor(number_) && std::abs(number_) < kExact) v = static_cast<long long>(number_);
  } else {
    v = parse_integer(text_);
  }
  if (!v || *v < lo || *v > hi)
    fail("must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + escaped_excerpt(text_) + "'");
  return *v;
}

const std::string& KeyValue::string() const {
  if (text_.empty()) fail("empty value");
  return text_;
}

std::string KeyValue::choice(const std::vector<std::string>& allowed) const {
  const std::string& v = string();
  for (const auto& a : allowed)
    if (v == a) return v;
  std::string list;
  for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
  fail("'" + escaped_excerpt(v) + "' is not one of: " + list);
}

bool KeyValue::boolean() const {
  const std::string& v = string();
  if (v == "true" || v == "on" || v == "yes" || v == "1") return true;
  if (v == "false" || v == "off" || v == "no" || v == "0") return false;
  fail("'" + v + "' is not a boolean (true/false)");
}

std::vector<std::string> KeyValue::list() const {
  const std::vector<std::string> items = split_list(string());
  for (std::size_t i = 0; i < items.size(); ++i)
    if (items[i].empty())
      fail(i == 0 ? "the list starts with a comma" : i + 1 == items.size() ? "the list ends with a comma" : "two commas in a row (an empty item)");
  if (items.empty()) fail("empty list");
  return items;
}

std::vector<double> KeyValue::numbers() const {
  std::vector<double> out;
  for (const std::string& item : split_list(string())) {
    const auto v = parse_number(item);
    if (!v) fail("not a number: '" + escaped_excerpt(item) + "'");
    out.push_back(*v);
  }
  return out;
}

// ---- the reader: the typed reads of KeyValue on the document's entries -------------------------

double IniReader::number(const std::string& key) { return value(key).number(); }
double IniReader::number_or(const std::string& key, double fallback) { return has(key) ? number(key) : fallback; }
double IniReader::number_in(const std::string& key, double lo, double hi) { return value(key).number_in(lo, hi); }
double IniReader::number_in_or(const std::string& key, double lo, double hi, double fallback) {
  return has(key) ? number_in(key, lo, hi) : fallback;
}
long long IniReader::integer(const std::string& key, long long lo, long long hi) { return value(key).integer(lo, hi); }
long long IniReader::integer_or(const std::string& key, long long lo, long long hi, long long fallback) {
  return has(key) ? integer(key, lo, hi) : fallback;
}
std::string IniReader::string(const std::string& key) { return value(key).string(); }
std::string IniReader::string_or(const std::string& key, const std::string& fallback) { return has(key) ? string(key) : fallback; }

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  int depth = 0;
  for (char c : text) {
    if (c == '(') ++depth;
    if (c == ')') --depth;
    if (c == ',' && depth == 0) {
      out.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!trim(cur).empty() || !out.empty()) out.push_back(trim(cur));
  return out;
}

double IniReader::positive_upto_or(const std::string& key, double hi, double fallback) {
  if (has(key)) return value(key).positive_upto(hi);
  // A default outside the range is the program's error, stated as the key's.
  if (!(fallback > 0)) fail(key, "must be > 0");
  if (fallback > hi) fail(key, "must be at most " + format_number(hi) + ", got " + format_number(fallback));
  return fallback;
}
bool IniReader::boolean_or(const std::string& key, bool fallback) { return has(key) ? value(key).boolean() : fallback; }
std::vector<double> IniReader::numbers(const std::string& key) { return value(key).numbers(); }
std::vector<std::string> IniReader::list(const std::string& key) { return value(key).list(); }
std::vector<std::string> IniReader::list_or(const std::string& key, const std::vector<std::string>& fallback) {
  return has(key) ? list(key) : fallback;
}
std::string IniReader::choice(const std::string& key, const std::vector<std::string>& allowed) { return value(key).choice(allowed); }
std::string IniReader::choice_or(const std::string& key, const std::vector<std::string>& allowed, const std::string& fallback) {
  return has(key) ? choice(key, allowed) : fallback;
}

void IniReader::finish() const {
  for (const auto& e : doc_.entries())
    if (!used_.count(e.key)) throw InputError(e.origin, e.line, e.key, "unknown key");
}

}  // namespace ftcmc::io
