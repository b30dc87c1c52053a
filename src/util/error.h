#pragma once
// Errors raised for bad user input or failed I/O. The CLI maps InputError and SolveError to exit
// code 2 and IoError to exit code 4.
#include <stdexcept>
#include <string>

namespace ftcmc {

/// Bad input: names the file, line and key where known. what() is the full user-facing message;
/// message() is the part after the location, so that a caller can re-locate it without repeating it.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, std::string key, const std::string& message)
      : std::runtime_error(format(file, line, key, message)),
        file_(std::move(file)), line_(line), key_(std::move(key)), message_(message) {}
  explicit InputError(const std::string& message) : std::runtime_error(message), line_(0), message_(message) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }

 private:
  static std::string format(const std::string& file, int line, const std::string& key,
                            const std::string& message) {
    // append() rather than operator+ chains: GCC 12 raises a false -Wrestrict on the latter.
    std::string s;
    s.append(file);
    if (line > 0) s.append(":").append(std::to_string(line));
    if (!s.empty()) s.append(": ");
    if (!key.empty()) s.append("key '").append(key).append("': ");
    s.append(message);
    return s;
  }
  std::string file_;
  int line_;
  std::string key_;
  std::string message_;
};

/// A numerical failure with no user error behind it (e.g. no trim exists). Also exit code 2 in the CLI.
class SolveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An output could not be written (disk full, I/O error). Completed work is kept where the message
/// says; exit code 4 in the CLI.
class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A printable excerpt of untrusted text: control and non-ASCII bytes as \xNN, at most max_chars
/// characters (then "..."), so that binary garbage never reaches the terminal raw.
inline std::string escaped_excerpt(const std::string& s, std::size_t max_chars = 60) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (out.size() >= max_chars) {
      out += "...";
      break;
    }
    const auto c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else if (c == '\\') {
      out += "\\\\";
    } else {
      out += "\\x";
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

}  // namespace ftcmc
