#pragma once
// The schema engine of every YAML reader in magvis (scenarios, run
// configurations, Tolles-Lawson coefficient files). A reader describes a
// mapping as a table of Fields (YAML key ↔ struct member, with its range) and
// of Keys with their own handler (nested sections, lists, presets), and a
// Reader walks the YAML tree against it:
//
// - key paths: every message names the key by its path from the document
//   root, `filter.mag_noise_nT`, `trajectory.items[2].laps`;
// - units live in the key names (`_deg`, `_m`, `_nT`, `_px`, ...): values are
//   taken as written, nothing is converted;
// - ranges: numbers (and list entries) checked against an open or closed
//   interval; lists of a fixed length; enumerations as one of a list of names;
// - unknown keys, duplicate keys and missing required keys are errors;
// - every problem of a file is collected, and the Error lists them together,
//   one a line: "FILE: path.to.key: what is wrong (the value)".
//
// A value that was rejected marks its path (good() is false), so that later
// cross-checks between keys can skip it instead of reporting twice.
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <ostream>
#include <set>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

#include "magvis/core/result.hpp"

namespace magvis::config {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- numbers ---

/// Shortest text that reads back to x (for messages).
std::string shortNumber(double x);
/// x with 17 significant digits (for files: reads back exactly).
std::string exactNumber(double x);
/// A string as a YAML double-quoted scalar.
std::string quoted(const std::string& s);

/// The allowed interval of a number, open or closed at each end.
struct Range {
  double lo = -kInf;
  double hi = kInf;
  bool lo_open = false;
  bool hi_open = false;

  constexpr bool contains(double x) const { return (lo_open ? x > lo : x >= lo) && (hi_open ? x < hi : x <= hi); }
  /// "must be > 0", "must be in [0, 1)", ...
  std::string describe() const;
};

inline constexpr Range kAny{};
inline constexpr Range kPositive{0.0, kInf, true, false};
inline constexpr Range kNonNegative{0.0, kInf, false, false};
inline constexpr Range kAtLeastOne{1.0, kInf, false, false};
inline constexpr Range kFraction{0.0, 1.0, false, false};
/// [lo, hi]
constexpr Range closed(double lo, double hi) { return Range{lo, hi, false, false}; }
/// [lo, ∞)
constexpr Range atLeast(double lo) { return Range{lo, kInf, false, false}; }

// ------------------------------------------------------------- the schema ---

/// A member that takes one of a fixed list of names (an enumeration): the
/// index of the name read is set, the name of the index got is written.
template <typename S>
struct Choice {
  std::vector<std::string> names;
  std::function<std::size_t(const S&)> get;
  std::function<void(S&, std::size_t)> set;
};

template <typename S>
using Member = std::variant<double S::*, float S::*, int S::*, std::uint64_t S::*, bool S::*, std::string S::*,
                            std::vector<double> S::*, std::vector<std::string> S::*, Choice<S>>;

/// All variants of a tagged mapping (see Field::variants).
inline constexpr unsigned kAllVariants = ~0u;

/// One YAML key ↔ one struct member.
template <typename S>
struct Field {
  const char* name;
  Member<S> member;
  Range range = kAny;                ///< numbers and list entries
  std::size_t count = 0;             ///< lists: required number of entries; 0: any
  unsigned variants = kAllVariants;  ///< tagged mappings (plan items): the variants that take the key
};

template <typename S>
using Fields = std::vector<Field<S>>;

/// A Field for an enumeration member, with the names of its values in order.
template <typename S, typename E>
Field<S> choice(const char* name, E S::*member, std::vector<std::pair<E, std::string>> values) {
  Choice<S> c;
  std::vector<E> order;
  for (auto& v : values) {
    order.push_back(v.first);
    c.names.push_back(std::move(v.second));
  }
  c.get = [member, order](const S& s) {
    for (std::size_t i = 0; i < order.size(); ++i) {
      if (order[i] == s.*member) return i;
    }
    return std::size_t{0};
  };
  c.set = [member, order](S& s, std::size_t i) { s.*member = order[i]; };
  return Field<S>{name, std::move(c)};
}

/// "a, b, c": the names of a list, for messages.
std::string listNames(const std::vector<std::string>& names);

// ------------------------------------------------------------------ input ---

/// A file's text. Errors name the file: "PATH: is a folder, not a WHAT",
/// "PATH: cannot open the WHAT (reason)", "PATH: cannot read the WHAT".
Result<std::string> readText(const std::string& path, const std::string& what);
/// YAML text → tree. A syntax error is one line naming the source and the
/// place: "SOURCE: invalid YAML at line L, column C: reason".
Result<YAML::Node> parseYaml(const std::string& text, const std::string& source);
/// A node as it appears in the file, for messages (flow style, shortened, quoted).
std::string show(const YAML::Node& n);
/// "path.key" (or "key" at the root).
std::string joinPath(const std::string& path, const std::string& key);

/// Reads a YAML tree into option structs, collecting every problem.
class Reader {
 public:
  using Handler = std::function<void(const YAML::Node& value, const std::string& path)>;
  /// A key of a mapping and what reads its value.
  struct Key {
    std::string name;
    Handler read;
    bool required = false;
  };

  explicit Reader(std::string source) : source_(std::move(source)) {}

  const std::string& source() const { return source_; }
  /// A problem at `path` ("" for the document): "SOURCE: path: what".
  void problem(const std::string& path, const std::string& what);
  /// A problem with the value at `path`: later cross-checks skip that key.
  void fail(const std::string& path, const std::string& what);
  /// Whether no value at `path` was rejected.
  bool good(const std::string& path) const { return failed_.count(path) == 0; }
  const std::vector<std::string>& problems() const { return problems_; }
  bool ok() const { return problems_.empty(); }
  /// Every problem, one a line.
  Error error() const;

  // Scalars. Each returns false (and reports) when the node is not one.
  bool readNumber(const YAML::Node& n, const std::string& path, double& out);
  bool readInt(const YAML::Node& n, const std::string& path, int& out);
  bool readUnsigned(const YAML::Node& n, const std::string& path, std::uint64_t& out);
  bool readBool(const YAML::Node& n, const std::string& path, bool& out);
  /// A null value reads as the empty string.
  bool readString(const YAML::Node& n, const std::string& path, std::string& out);
  /// A list of numbers, each in `range`; `count` entries unless 0.
  bool readNumbers(const YAML::Node& n, const std::string& path, const Range& range, std::size_t count,
                   std::vector<double>& out);
  /// A list of strings; `count` entries unless 0.
  bool readStrings(const YAML::Node& n, const std::string& path, std::size_t count, std::vector<std::string>& out);
  // A list of `count` entries (0: any number), each read by `one(node, path, value)`; `what` names the list.
  template <class T, class ReadOne>
  bool readList(const YAML::Node& n, const std::string& path, std::size_t count, const char* what, ReadOne one,
                std::vector<T>& out);
  /// One of `names`: its index.
  bool readChoice(const YAML::Node& n, const std::string& path, const std::vector<std::string>& names,
                  std::size_t& out);
  bool checkRange(const std::string& path, double x, const Range& range);

  /// Reads one field's value into s (left unchanged when rejected).
  template <typename S>
  void readField(const Field<S>& f, const YAML::Node& v, const std::string& path, S& s);
  /// Appends a Key per field (required or optional). The handlers keep
  /// references to `s` and to `specs` (a static table).
  template <typename S>
  void addFields(std::vector<Key>& keys, S& s, const Fields<S>& specs, bool required = false) {
    for (const auto& f : specs) {
      keys.push_back(
          {f.name, [this, &s, &f](const YAML::Node& v, const std::string& p) { readField(f, v, p, s); }, required});
    }
  }
  /// A mapping of `specs` only.
  template <typename S>
  void readSection(const YAML::Node& n, const std::string& path, S& s, const Fields<S>& specs, bool required = false) {
    std::vector<Key> keys;
    addFields(keys, s, specs, required);
    readMapping(n, path, keys);
  }
  /// Reads a mapping: each key by its handler; unknown, duplicate, non-scalar
  /// and missing required keys are problems. A null node is an empty mapping
  /// (an empty section: all defaults, unless keys are required).
  void readMapping(const YAML::Node& n, const std::string& path, const std::vector<Key>& keys);
  /// A Key whose value is a mapping of `specs` (a nested section).
  template <typename S>
  Key section(const std::string& name, S& s, const Fields<S>& specs, bool required = false,
              bool required_keys = false) {
    return Key{name,
               [this, &s, &specs, required_keys](const YAML::Node& v, const std::string& p) {
                 readSection(v, p, s, specs, required_keys);
               },
               required};
  }

 private:
  std::string source_;
  std::vector<std::string> problems_;
  std::set<std::string> failed_;  // paths whose value was rejected
};

template <typename S>
void Reader::readField(const Field<S>& f, const YAML::Node& v, const std::string& path, S& s) {
  std::visit(
      [&](const auto& member) {
        using M = std::decay_t<decltype(member)>;
        if constexpr (std::is_same_v<M, double S::*>) {
          double x = 0.0;
          if (readNumber(v, path, x) && checkRange(path, x, f.range)) s.*member = x;
        } else if constexpr (std::is_same_v<M, float S::*>) {
          double x = 0.0;
          if (readNumber(v, path, x) && checkRange(path, x, f.range)) {
            if (!(std::abs(x) <= static_cast<double>(std::numeric_limits<float>::max()))) {
              fail(path, show(v) + " is out of the range of a float");
            } else {
              s.*member = static_cast<float>(x);
            }
          }
        } else if constexpr (std::is_same_v<M, int S::*>) {
          int x = 0;
          if (readInt(v, path, x) && checkRange(path, static_cast<double>(x), f.range)) s.*member = x;
        } else if constexpr (std::is_same_v<M, std::uint64_t S::*>) {
          std::uint64_t x = 0;
          if (readUnsigned(v, path, x) && checkRange(path, static_cast<double>(x), f.range)) s.*member = x;
        } else if constexpr (std::is_same_v<M, bool S::*>) {
          bool x = false;
          if (readBool(v, path, x)) s.*member = x;
        } else if constexpr (std::is_same_v<M, std::string S::*>) {
          std::string x;
          if (readString(v, path, x)) s.*member = std::move(x);
        } else if constexpr (std::is_same_v<M, std::vector<double> S::*>) {
          std::vector<double> x;
          if (readNumbers(v, path, f.range, f.count, x)) s.*member = std::move(x);
        } else if constexpr (std::is_same_v<M, std::vector<std::string> S::*>) {
          std::vector<std::string> x;
          if (readStrings(v, path, f.count, x)) s.*member = std::move(x);
        } else {
          static_assert(std::is_same_v<M, Choice<S>>);
          std::size_t i = 0;
          if (readChoice(v, path, member.names, i)) member.set(s, i);
        }
      },
      f.member);
}

// ----------------------------------------------------------------- output ---

/// The value of one field as YAML text (numbers with 17 significant digits,
/// strings double-quoted, lists in flow style, choices by name).
template <typename S>
std::string valueText(const Field<S>& f, const S& s) {
  return std::visit(
      [&](const auto& member) -> std::string {
        using M = std::decay_t<decltype(member)>;
        if constexpr (std::is_same_v<M, double S::*>) {
          return exactNumber(s.*member);
        } else if constexpr (std::is_same_v<M, float S::*>) {
          return exactNumber(static_cast<double>(s.*member));
        } else if constexpr (std::is_same_v<M, int S::*> || std::is_same_v<M, std::uint64_t S::*>) {
          return std::to_string(s.*member);
        } else if constexpr (std::is_same_v<M, bool S::*>) {
          return s.*member ? "true" : "false";
        } else if constexpr (std::is_same_v<M, std::string S::*>) {
          return quoted(s.*member);
        } else if constexpr (std::is_same_v<M, std::vector<double> S::*>) {
          std::string list = "[";
          for (const double x : s.*member) list += (list.size() > 1 ? ", " : "") + exactNumber(x);
          return list + "]";
        } else if constexpr (std::is_same_v<M, std::vector<std::string> S::*>) {
          std::string list = "[";
          for (const auto& x : s.*member) list += (list.size() > 1 ? ", " : "") + quoted(x);
          return list + "]";
        } else {
          return member.names.at(member.get(s));
        }
      },
      f.member);
}

/// Writes the fields of `specs` (those of the variants in `variants`), one
/// key a line after `indent`.
template <typename S>
void writeFields(std::ostream& out, const std::string& indent, const S& s, const Fields<S>& specs,
                 unsigned variants = kAllVariants) {
  for (const auto& f : specs) {
    if (f.variants & variants) out << indent << f.name << ": " << valueText(f, s) << "\n";
  }
}

/// "name:" and the fields of `specs` below it, indented by two more spaces.
template <typename S>
void writeSection(std::ostream& out, const std::string& indent, const char* name, const S& s, const Fields<S>& specs) {
  out << indent << name << ":\n";
  writeFields(out, indent + "  ", s, specs);
}

}  // namespace magvis::config
