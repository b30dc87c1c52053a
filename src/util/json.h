#pragma once
// Minimal JSON object writer for the CLI's --json output: numbers with round-trip precision.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace ftcmc {

class JsonObject {
 public:
  JsonObject& num(const std::string& k, double v) { return raw(k, number(v)); }
  JsonObject& str(const std::string& k, const std::string& v) { return raw(k, quote(v)); }
  JsonObject& boolean(const std::string& k, bool v) { return raw(k, v ? "true" : "false"); }
  JsonObject& array(const std::string& k, const std::vector<double>& v) {
    std::string s = "[";
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + number(v[i]);
    return raw(k, s + "]");
  }
  JsonObject& object(const std::string& k, const JsonObject& o) { return raw(k, o.str()); }
  JsonObject& raw(const std::string& k, const std::string& v) {
    body_ += (body_.empty() ? "" : ", ") + quote(k) + ": " + v;
    return *this;
  }
  std::string str() const { return "{" + body_ + "}"; }

  static std::string number(double v) {
    if (!std::isfinite(v)) return "null";
    char b[32];
    std::snprintf(b, sizeof b, "%.17g", v);
    return b;
  }
  static std::string quote(const std::string& s) {
    std::string o = "\"";
    for (char c : s) {
      if (c == '"' || c == '\\') o += '\\', o += c;
      else if (c == '\n') o += "\\n";
      else if (static_cast<unsigned char>(c) < 0x20) {
        char b[8];
        std::snprintf(b, sizeof b, "\\u%04x", c);
        o += b;
      } else o += c;
    }
    return o + "\"";
  }

 private:
  std::string body_;
};

}  // namespace ftcmc
