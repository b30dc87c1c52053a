#pragma once
// Errors raised for bad user input. The CLI maps InputError to exit code 2.
#include <stdexcept>
#include <string>

namespace ftcmc {

/// Bad input: names the file, line and key where known. what() is the full user-facing message.
class InputError : public std::runtime_error {
 public:
  InputError(std::string file, int line, std::string key, const std::string& message)
      : std::runtime_error(format(file, line, key, message)),
        file_(std::move(file)), line_(line), key_(std::move(key)) {}
  explicit InputError(const std::string& message) : std::runtime_error(message), line_(0) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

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
};

/// A numerical failure with no user error behind it (e.g. no trim exists). Also exit code 2 in the CLI.
class SolveError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ftcmc
