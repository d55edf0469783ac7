#include "magvis/config/schema.hpp"

#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

namespace magvis::config {

namespace {

/// Text of a scalar without one leading '+' (from_chars does not take it).
std::string_view withoutPlus(const std::string& s) {
  std::string_view v(s);
  if (!v.empty() && v.front() == '+') v.remove_prefix(1);
  return v;
}

}  // namespace

// ---------------------------------------------------------------- numbers ---

std::string shortNumber(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

std::string exactNumber(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::general, 17);
  return std::string(buf, r.ptr);
}

std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (c) {
      case '"': q += "\\\""; break;
      case '\\': q += "\\\\"; break;
      case '\n': q += "\\n"; break;
      case '\t': q += "\\t"; break;
      case '\r': q += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\x%02x", static_cast<unsigned>(c));
          q += buf;
        } else {
          q += ch;
        }
    }
  }
  return q + "\"";
}

std::string Range::describe() const {
  if (hi == kInf) return std::string(lo_open ? "must be > " : "must be >= ") + shortNumber(lo);
  if (lo == -kInf) return std::string(hi_open ? "must be < " : "must be <= ") + shortNumber(hi);
  return std::string("must be in ") + (lo_open ? "(" : "[") + shortNumber(lo) + ", " + shortNumber(hi) +
         (hi_open ? ")" : "]");
}

std::string listNames(const std::vector<std::string>& names) {
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  return list;
}

// ------------------------------------------------------------------ input ---

Result<std::string> readText(const std::string& path, const std::string& what) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) return Error{path + ": is a folder, not a " + what};
  std::ifstream in(path, std::ios::binary);
  if (!in) return Error{path + ": cannot open the " + what + " (" + std::strerror(errno) + ")"};
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) return Error{path + ": cannot read the " + what};
  return text.str();
}

Result<YAML::Node> parseYaml(const std::string& text, const std::string& source) {
  try {
    return YAML::Load(text);
  } catch (const YAML::Exception& e) {
    std::string where;
    if (!e.mark.is_null()) {
      where = " at line " + std::to_string(e.mark.line + 1) + ", column " + std::to_string(e.mark.column + 1);
    }
    return Error{source + ": invalid YAML" + where + ": " + e.msg};
  }
}

std::string show(const YAML::Node& n) {
  if (!n || n.IsNull()) return "null";
  std::string text;
  if (n.IsScalar()) {
    text = n.Scalar();
  } else {
    YAML::Emitter e;
    e.SetMapFormat(YAML::Flow);
    e.SetSeqFormat(YAML::Flow);
    e << n;
    text = e.c_str();
  }
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return "'" + text + "'";
}

std::string joinPath(const std::string& path, const std::string& key) { return path.empty() ? key : path + "." + key; }

// ----------------------------------------------------------------- reader ---

void Reader::problem(const std::string& path, const std::string& what) {
  problems_.push_back(source_ + ": " + (path.empty() ? "" : path + ": ") + what);
}

void Reader::fail(const std::string& path, const std::string& what) {
  problem(path, what);
  failed_.insert(path);
}

Error Reader::error() const {
  std::string message;
  for (const auto& p : problems_) message += (message.empty() ? "" : "\n") + p;
  return Error{message};
}

bool Reader::checkRange(const std::string& path, double x, const Range& range) {
  if (range.contains(x)) return true;
  fail(path, range.describe() + " (got " + shortNumber(x) + ")");
  return false;
}

bool Reader::readNumber(const YAML::Node& n, const std::string& path, double& out) {
  if (!n.IsScalar()) {
    fail(path, n.IsNull() ? "has no value (expected a number)" : show(n) + " is not a number");
    return false;
  }
  const std::string_view t = withoutPlus(n.Scalar());
  double x = 0.0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || r.ec == std::errc::invalid_argument || r.ptr != t.data() + t.size()) {
    fail(path, show(n) + " is not a number");
    return false;
  }
  if (r.ec != std::errc() || !std::isfinite(x)) {
    fail(path, show(n) + " is not a finite number");
    return false;
  }
  out = x;
  return true;
}

bool Reader::readInt(const YAML::Node& n, const std::string& path, int& out) {
  if (!n.IsScalar()) {
    fail(path, n.IsNull() ? "has no value (expected an integer)" : show(n) + " is not an integer");
    return false;
  }
  const std::string_view t = withoutPlus(n.Scalar());
  int x = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) {
    fail(path, show(n) + " is not an integer");
    return false;
  }
  out = x;
  return true;
}

bool Reader::readUnsigned(const YAML::Node& n, const std::string& path, std::uint64_t& out) {
  if (!n.IsScalar()) {
    fail(path, n.IsNull() ? "has no value (expected an unsigned 64-bit integer)"
                          : show(n) + " is not an unsigned 64-bit integer");
    return false;
  }
  const std::string_view t = withoutPlus(n.Scalar());
  std::uint64_t x = 0;
  const auto r = std::from_chars(t.data(), t.data() + t.size(), x);
  if (t.empty() || r.ec != std::errc() || r.ptr != t.data() + t.size()) {
    fail(path, show(n) + " is not an unsigned 64-bit integer");
    return false;
  }
  out = x;
  return true;
}

bool Reader::readBool(const YAML::Node& n, const std::string& path, bool& out) {
  bool x = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, x)) {
    fail(path, n.IsNull() ? "has no value (expected true or false)" : show(n) + " is not true or false");
    return false;
  }
  out = x;
  return true;
}

bool Reader::readString(const YAML::Node& n, const std::string& path, std::string& out) {
  if (n.IsNull()) {
    out.clear();
    return true;
  }
  if (!n.IsScalar()) {
    fail(path, show(n) + " is not a string");
    return false;
  }
  out = n.Scalar();
  return true;
}

template <class T, class ReadOne>
bool Reader::readList(const YAML::Node& n, const std::string& path, std::size_t count, const char* what, ReadOne one,
                      std::vector<T>& out) {
  std::vector<T> v;
  if (n.IsSequence()) {
    bool ok = true;
    for (std::size_t i = 0; i < n.size(); ++i) {
      T x{};
      if (one(n[i], path + "[" + std::to_string(i) + "]", x)) {
        v.push_back(std::move(x));
      } else {
        ok = false;
      }
    }
    if (!ok) {
      failed_.insert(path);
      return false;
    }
  } else if (!n.IsNull()) {
    fail(path, show(n) + " is not a list of " + what);
    return false;
  }
  if (count != 0 && v.size() != count) {
    fail(path, "must have " + std::to_string(count) + " entries (got " + std::to_string(v.size()) + ")");
    return false;
  }
  out = std::move(v);
  return true;
}

bool Reader::readNumbers(const YAML::Node& n, const std::string& path, const Range& range, std::size_t count,
                         std::vector<double>& out) {
  return readList<double>(
      n, path, count, "numbers",
      [&](const YAML::Node& e, const std::string& where, double& x) {
        return readNumber(e, where, x) && checkRange(where, x, range);
      },
      out);
}

bool Reader::readStrings(const YAML::Node& n, const std::string& path, std::size_t count,
                         std::vector<std::string>& out) {
  return readList<std::string>(
      n, path, count, "names",
      [&](const YAML::Node& e, const std::string& where, std::string& x) { return readString(e, where, x); }, out);
}

bool Reader::readChoice(const YAML::Node& n, const std::string& path, const std::vector<std::string>& names,
                        std::size_t& out) {
  if (!n.IsScalar()) {
    fail(path, (n.IsNull() ? std::string("has no value") : show(n) + " is not a name") + " (expected one of " +
                   listNames(names) + ")");
    return false;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (n.Scalar() == names[i]) {
      out = i;
      return true;
    }
  }
  fail(path, show(n) + " is not one of " + listNames(names));
  return false;
}

void Reader::readMapping(const YAML::Node& n, const std::string& path, const std::vector<Key>& keys) {
  std::set<std::string> seen;
  if (!n.IsNull()) {
    if (!n.IsMap()) {
      fail(path, show(n) + " is not a mapping of keys");
      return;
    }
    std::string expected;
    for (const auto& k : keys) expected += (expected.empty() ? "" : ", ") + k.name;
    for (const auto& kv : n) {
      if (!kv.first.IsScalar()) {
        problem(path, show(kv.first) + " is not a key name");
        continue;
      }
      const std::string key = kv.first.Scalar();
      const std::string where = joinPath(path, key);
      if (!seen.insert(key).second) {
        fail(where, "duplicate key");
        continue;
      }
      const Key* k = nullptr;
      for (const auto& c : keys) {
        if (c.name == key) k = &c;
      }
      if (k == nullptr) {
        problem(where, "unknown key (expected " + expected + ")");
        continue;
      }
      k->read(kv.second, where);
    }
  }
  for (const auto& k : keys) {
    if (k.required && seen.count(k.name) == 0) fail(joinPath(path, k.name), "required key is missing");
  }
}

}  // namespace magvis::config
