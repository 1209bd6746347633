#pragma once
/// \file json.hpp
/// A minimal JSON object writer for the CLI's --json outputs (flat objects, numbers, strings,
/// booleans, null, arrays of numbers). Non-finite numbers are written as null.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

namespace granmix::io {

class JsonObject {
 public:
  JsonObject& num(const std::string& key, double v) {
    field(key);
    if (std::isfinite(v)) {
      std::ostringstream s;
      s << std::setprecision(std::numeric_limits<double>::max_digits10) << v;
      out_ += s.str();
    } else {
      out_ += "null";
    }
    return *this;
  }
  JsonObject& integer(const std::string& key, std::int64_t v) {
    field(key);
    out_ += std::to_string(v);
    return *this;
  }
  JsonObject& boolean(const std::string& key, bool v) {
    field(key);
    out_ += v ? "true" : "false";
    return *this;
  }
  JsonObject& null(const std::string& key) {
    field(key);
    out_ += "null";
    return *this;
  }
  JsonObject& str(const std::string& key, const std::string& v) {
    field(key);
    out_ += quote(v);
    return *this;
  }
  JsonObject& array(const std::string& key, const std::vector<double>& v) {
    field(key);
    out_ += "[";
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (i) out_ += ", ";
      std::ostringstream s;
      s << std::setprecision(std::numeric_limits<double>::max_digits10) << v[i];
      out_ += std::isfinite(v[i]) ? s.str() : "null";
    }
    out_ += "]";
    return *this;
  }
  /// Embed an already serialised JSON value.
  JsonObject& raw(const std::string& key, const std::string& json) {
    field(key);
    out_ += json;
    return *this;
  }
  std::string str() const { return out_ + (out_.empty() ? "{}" : "}"); }

  /// `v` as a quoted string: '"', '\', newline and tab escaped, other control characters and
  /// DEL as \uXXXX. The same escapes are valid in a TOML basic string (io::toml_quote()).
  static std::string quote(const std::string& v) {
    std::string t = "\"";
    for (char c : v) {
      switch (c) {
        case '"': t += "\\\""; break;
        case '\\': t += "\\\\"; break;
        case '\n': t += "\\n"; break;
        case '\t': t += "\\t"; break;
        default:
          if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {  // (TOML allows no raw DEL)
            char buf[8];
            std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned char>(c));
            t += buf;
          } else {
            t += c;
          }
      }
    }
    return t + "\"";
  }

 private:
  void field(const std::string& key) {
    out_ += out_.empty() ? "{" : ", ";
    out_ += quote(key) + ": ";
  }
  std::string out_;
};

}  // namespace granmix::io
