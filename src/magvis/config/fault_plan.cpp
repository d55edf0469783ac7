#include "magvis/config/fault_plan.hpp"

#include <vector>

#include "magvis/config/schema.hpp"

namespace magvis::config {

namespace {

constexpr const char* kFormat = "magvis-faults";

struct FaultEntry {
  net::FaultKind kind = net::FaultKind::drop;
  double from_s = 0.0, to_s = 0.0, fraction = 1.0, shift_s = 0.0;
  std::vector<std::string> sensors;
};

const Fields<FaultEntry>& faultFields() {
  using S = FaultEntry;
  using K = net::FaultKind;
  static const Fields<S> f{
      choice<S, K>("kind", &S::kind,
                   {{K::outage, "outage"},
                    {K::drop, "drop"},
                    {K::nan, "nan"},
                    {K::future, "future"},
                    {K::clock_jump, "clock_jump"},
                    {K::delay, "delay"},
                    {K::duplicate, "duplicate"}}),
      {"from_s", &S::from_s, closed(0.0, 1e9)},
      {"to_s", &S::to_s, Range{0.0, 1e9, true, false}},
      {"fraction", &S::fraction, kFraction},
      {"shift_s", &S::shift_s, Range{0.0, 1e8, true, false}},
      {"sensors", &S::sensors},
  };
  return f;
}

}  // namespace

Result<net::FaultPlan> readFaultPlan(const std::string& path) {
  auto text = readText(path, "fault plan");
  if (!text) return text.error();
  auto root = parseYaml(*text, path);
  if (!root) return root.error();
  Reader r(path);
  std::string format;
  net::FaultPlan plan;
  std::vector<FaultEntry> entries;
  std::vector<std::vector<bool>> given;  // per entry: shift_s, sensors, from_s, to_s written
  try {
    std::vector<Reader::Key> keys;
    keys.push_back({"format", [&](const YAML::Node& v, const std::string& p) { r.readString(v, p, format); }, true});
    keys.push_back({"seed", [&](const YAML::Node& v, const std::string& p) { r.readUnsigned(v, p, plan.seed); }});
    keys.push_back({"faults",
                    [&](const YAML::Node& v, const std::string& p) {
                      if (!v.IsSequence()) {
                        r.fail(p, show(v) + " is not a list of faults");
                        return;
                      }
                      entries.assign(v.size(), FaultEntry{});
                      given.assign(v.size(), std::vector<bool>(2, false));
                      for (std::size_t i = 0; i < v.size(); ++i) {
                        const std::string at = p + "[" + std::to_string(i) + "]";
                        if (v[i].IsMap()) {
                          given[i][0] = static_cast<bool>(v[i]["shift_s"]);
                          given[i][1] = static_cast<bool>(v[i]["sensors"]);
                        }
                        std::vector<Reader::Key> fk;
                        r.addFields(fk, entries[i], faultFields());
                        for (Reader::Key& k : fk)
                          k.required = k.name == "kind" || k.name == "from_s" || k.name == "to_s";
                        r.readMapping(v[i], at, fk);
                      }
                    },
                    true});
    const YAML::Node& doc = *root;
    if (doc.IsMap() || doc.IsNull()) {
      r.readMapping(doc, "", keys);
    } else {
      r.problem("", "the document is not a mapping (got " + show(doc) + "; expected format: " + kFormat + ")");
    }
  } catch (const YAML::Exception& e) {
    r.problem("", std::string("cannot read the YAML: ") + e.what());
  }
  if (r.good("format") && !format.empty() && format != kFormat) r.fail("format", "'" + format + "' is not " + kFormat);

  for (std::size_t i = 0; i < entries.size(); ++i) {
    const FaultEntry& e = entries[i];
    const std::string at = "faults[" + std::to_string(i) + "]";
    net::Fault f;
    f.kind = e.kind;
    f.from_s = e.from_s;
    f.to_s = e.to_s;
    f.fraction = e.fraction;
    f.shift_s = e.shift_s;
    const bool shifting = e.kind == net::FaultKind::future || e.kind == net::FaultKind::clock_jump ||
                          e.kind == net::FaultKind::delay;
    if (r.good(at + ".kind") && shifting && !given[i][0])
      r.problem(at, std::string("shift_s is required by kind ") + net::toString(e.kind));
    if (r.good(at + ".kind") && !shifting && given[i][0])
      r.problem(at + ".shift_s", std::string("kind ") + net::toString(e.kind) + " takes no shift");
    if (r.good(at + ".from_s") && r.good(at + ".to_s") && !(e.from_s < e.to_s))
      r.fail(at + ".to_s", shortNumber(e.to_s) + " is not after from_s " + shortNumber(e.from_s));
    if (given[i][1]) {
      f.types = 0;
      for (const std::string& name : e.sensors) {
        bool known = false;
        for (std::size_t k = 0; k < net::kMessageTypeCount; ++k) {
          const auto type = static_cast<net::MessageType>(k);
          if (type != net::MessageType::solution && name == net::toString(type)) {
            f.types |= 1u << k;
            known = true;
          }
        }
        if (!known)
          r.fail(at + ".sensors",
                 "'" + name + "' is not a sensor (imu, scalar_mag, vector_mag, baro, position_fix, camera_frame)");
      }
      if (e.sensors.empty()) r.fail(at + ".sensors", "is empty");
    } else {
      f.types &= ~(1u << static_cast<unsigned>(net::MessageType::solution));
    }
    plan.faults.push_back(f);
  }
  if (!r.ok()) return r.error();
  if (auto c = net::checkFaultPlan(plan); !c) return Error{path + ": " + c.error().message};
  return plan;
}

}  // namespace magvis::config
