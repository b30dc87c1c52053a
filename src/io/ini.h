#pragma once
// INI documents read through Boost.Program_options' config parser, with the line of every key kept so
// that errors name file, line and key. This is the only file that sees Boost.Program_options' parser.
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

namespace ftcmc::io {

/// key=value overrides, from --set or a campaign, in the order given.
using Overrides = std::vector<std::pair<std::string, std::string>>;

struct IniEntry {
  std::string key;    ///< "section.name"
  std::string value;  ///< trimmed, comment stripped
  std::string origin; ///< file path, or "--set" for command-line overrides
  int line = 0;       ///< 1-based line in origin; 0 for overrides
};

class IniDoc {
 public:
  /// Parses a file; throws InputError on a syntax error or a duplicate key.
  static IniDoc parse_file(const std::string& path);
  /// Parses text under the given display name.
  static IniDoc parse_string(const std::string& text, const std::string& name);

  const std::string& name() const { return name_; }
  const std::string& text() const { return text_; }
  const std::vector<IniEntry>& entries() const { return entries_; }
  const IniEntry* find(const std::string& key) const;
  /// The entries as INI text ("[section]" + "key = value"), overrides included: what was really used.
  std::string effective_text() const;
  /// Replaces or adds a key. origin/line say where the value comes from (a --set, or a campaign
  /// file's line), so that an error about it points there. Throws InputError for a key or value that
  /// the INI text could not hold (see check_assignment).
  void set(const std::string& key, const std::string& value, const std::string& origin = "--set", int line = 0);

 private:
  std::string name_, text_;
  std::vector<IniEntry> entries_;
};

/// Without leading and trailing blanks (space, tab, CR, LF).
std::string trim(const std::string& s);

/// The items of a comma-separated list, trimmed; a comma inside parentheses does not split
/// ("none, doublet(1, 2, 3)" is two items). An empty text gives none; an empty item (two commas in a
/// row, a leading or a trailing comma) is kept as "", for the caller to refuse.
std::vector<std::string> split_list(const std::string& text);

/// Splits "key=value" (from --set) into its parts; throws InputError if there is no '=' or if the
/// key or value is refused by check_assignment.
std::pair<std::string, std::string> split_assignment(const std::string& kv);

/// Refuses what an INI line cannot hold unchanged: a key that is not section.name of letters, digits,
/// '_' and '-', and a value with a control character or a '#' (which would start a comment when the
/// effective text is read back), so that the stored text always parses to what was run.
void check_assignment(const std::string& key, const std::string& value, const std::string& origin, int line);

/// One key's value, read with the checks every reader applies: from an entry of a file (its text,
/// with the file and line its messages name), or a number or word a program gives (a campaign's
/// drawn value: no text is parsed). IniReader's typed reads are these, on the file's entries.
class KeyValue {
 public:
  explicit KeyValue(const IniEntry& e);
  KeyValue(std::string key, double number);     ///< a drawn number; its text, for messages, is %.17g
  KeyValue(std::string key, std::string word);  ///< a drawn word (a choice of words)
  const std::string& key() const { return key_; }
  const std::string& text() const { return text_; }
  /// The file that wrote it ("--set" for a command-line override, "" for a drawn value).
  const std::string& origin() const { return origin_; }

  double number() const;
  /// A finite number in [lo, hi].
  double number_in(double lo, double hi) const;
  /// In (0, hi]: "must be > 0", "must be at most hi, got v".
  double positive_upto(double hi) const;
  /// A whole number in [lo, hi] (see parse_integer).
  long long integer(long long lo, long long hi) const;
  /// The text, which must not be empty.
  const std::string& string() const;
  /// One of the listed words.
  std::string choice(const std::vector<std::string>& allowed) const;
  /// true/on/yes/1 or false/off/no/0.
  bool boolean() const;
  /// A comma-separated list without empty items (split_list).
  std::vector<std::string> list() const;
  /// A comma-separated list of finite numbers.
  std::vector<double> numbers() const;
  /// Throws InputError at the value's file, line and key.
  [[noreturn]] void fail(const std::string& message) const;

 private:
  std::string key_, text_, origin_;
  int line_ = 0;
  bool has_number_ = false;
  double number_ = 0;
};

/// Typed, checked access to an IniDoc. Every key read is marked used; finish() rejects the rest.
class IniReader {
 public:
  explicit IniReader(const IniDoc& doc) : doc_(doc) {}

  double number(const std::string& key);
  double number_or(const std::string& key, double fallback);
  /// A finite number in [lo, hi].
  double number_in(const std::string& key, double lo, double hi);
  double number_in_or(const std::string& key, double lo, double hi, double fallback);
  /// A whole number in [lo, hi] (digits, or a decimal/exponent form whose value is exact and whole).
  long long integer(const std::string& key, long long lo, long long hi);
  long long integer_or(const std::string& key, long long lo, long long hi, long long fallback);
  std::string string(const std::string& key);
  std::string string_or(const std::string& key, const std::string& fallback);
  /// In (0, hi]: "must be > 0", "must be at most hi, got v".
  double positive_upto_or(const std::string& key, double hi, double fallback);
  /// true/on/yes/1 or false/off/no/0.
  bool boolean_or(const std::string& key, bool fallback);
  /// A comma-separated list of finite numbers (parse_number: deg(x) allowed), at least one.
  std::vector<double> numbers(const std::string& key);
  /// A comma-separated list (split_list), every item non-empty: two commas in a row, a leading or a
  /// trailing comma, and an empty list are refused with the key's file and line.
  std::vector<std::string> list(const std::string& key);
  std::vector<std::string> list_or(const std::string& key, const std::vector<std::string>& fallback);
  /// One of the listed words.
  std::string choice(const std::string& key, const std::vector<std::string>& allowed);
  std::string choice_or(const std::string& key, const std::vector<std::string>& allowed,
                        const std::string& fallback);
  bool has(const std::string& key) const {
    asked_.insert(key);
    return doc_.find(key) != nullptr;
  }
  /// The keys present that start with `prefix`, in the document's order (not marked used).
  std::vector<std::string> keys_under(const std::string& prefix) const;
  /// Every key asked for, present or not: what the reader of a file knows (for the tests that keep
  /// the key definitions complete).
  const std::set<std::string>& asked() const { return asked_; }

  /// Throws InputError (file, line, key) with the given message.
  [[noreturn]] void fail(const std::string& key, const std::string& message) const;
  /// Throws for the first key present in the document and never read.
  void finish() const;
  /// The value of a key that is present (marked used), for the checks of KeyValue.
  KeyValue value(const std::string& key);

 private:
  const IniEntry& require(const std::string& key);
  const IniDoc& doc_;
  std::set<std::string> used_;
  mutable std::set<std::string> asked_;
};

/// Strict number parsing: the whole text must be a finite number. Accepts "deg(x)" for x degrees.
std::optional<double> parse_number(const std::string& text);
/// Strict whole-number parsing: digits with an optional sign, or a number such as 1e6 whose value is
/// whole and below 2^53 (exactly representable). Nothing else: 1.5, 1e30 and "7 apples" are refused.
std::optional<long long> parse_integer(const std::string& text);

/// A number for a message: up to 10 significant digits, no trailing zeros.
std::string format_number(double v);

/// The INI files read are configuration, not data: larger files are refused unread.
constexpr std::size_t kMaxIniBytes = 4u << 20;

}  // namespace ftcmc::io
