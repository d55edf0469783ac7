#include "magvis/io/filter_config.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <vector>

namespace magvis::io {

Result<void> readFilterConfig(const std::string& path, engine::NavigatorOptions& o) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const std::exception& e) {
    return Error{path + ": cannot read YAML: " + e.what()};
  }
  if (!root.IsMap() || !root["filter"]) return Error{path + ": no 'filter' section"};
  for (const auto& kv : root)
    if (kv.first.as<std::string>() != "filter")
      return Error{path + ": " + kv.first.as<std::string>() + ": unknown section (expected filter)"};
  const YAML::Node f = root["filter"];
  if (!f.IsMap()) return Error{path + ": 'filter' must be a mapping"};

  enum Range { kPositive, kNonNegative, kProbability };
  struct Key {
    const char* name;
    double* value;
    Range range;
  };
  const std::vector<Key> keys{{"init_pos_sigma_m", &o.init_pos_sigma_m, kPositive},
                              {"init_vel_sigma_m_s", &o.init_vel_sigma_m_s, kPositive},
                              {"init_tilt_sigma_rad", &o.init_tilt_sigma_rad, kPositive},
                              {"init_heading_sigma_rad", &o.init_heading_sigma_rad, kPositive},
                              {"mag_bias_sigma_nT", &o.mag_bias_sigma_nT, kPositive},
                              {"mag_bias_tau_s", &o.mag_bias_tau_s, kPositive},
                              {"mag_noise_nT", &o.mag_noise_nT, kPositive},
                              {"baro_bias_sigma_m", &o.baro_bias_sigma_m, kPositive},
                              {"baro_bias_tau_s", &o.baro_bias_tau_s, kPositive},
                              {"baro_noise_m", &o.baro_noise_m, kPositive},
                              {"gate_probability", &o.gate_probability, kProbability}};
  std::string errors;
  const auto bad = [&](const std::string& key, const std::string& what) {
    errors += (errors.empty() ? "" : "\n") + path + ": filter." + key + ": " + what;
  };
  for (const auto& kv : f) {
    const std::string key = kv.first.as<std::string>();
    const std::string text = YAML::Dump(kv.second);
    if (key == "imu_grade") {
      std::string g;
      try {
        g = kv.second.as<std::string>();
      } catch (const YAML::Exception&) {
        bad(key, "'" + text + "' is not a name");
        continue;
      }
      if (auto m = ins::gradePreset(g))
        o.imu = *m;
      else
        bad(key, "unknown grade '" + g + "' (expected one of " + ins::kGradeNames + ")");
      continue;
    }
    if (key == "covariance_propagation") {
      const std::string v = kv.second.IsScalar() ? kv.second.as<std::string>() : text;
      if (v == "accumulated")
        o.propagation = engine::CovariancePropagation::kAccumulated;
      else if (v == "every_imu")
        o.propagation = engine::CovariancePropagation::kEveryImu;
      else
        bad(key, "'" + v + "' (expected accumulated or every_imu)");
      continue;
    }
    const Key* k = nullptr;
    for (const Key& c : keys)
      if (key == c.name) k = &c;
    if (!k) {
      std::string names = "imu_grade, covariance_propagation";
      for (const Key& c : keys) names += std::string(", ") + c.name;
      bad(key, "unknown key (expected " + names + ")");
      continue;
    }
    double v = 0.0;
    try {
      v = kv.second.as<double>();
    } catch (const YAML::Exception&) {
      bad(key, "'" + text + "' is not a number");
      continue;
    }
    if (!std::isfinite(v) || (k->range == kPositive && !(v > 0.0)) || (k->range == kNonNegative && !(v >= 0.0)) ||
        (k->range == kProbability && !(v >= 0.0 && v < 1.0))) {
      bad(key, text + " is out of range (" +
                   std::string(k->range == kProbability ? "0 <= p < 1" : k->range == kPositive ? "> 0" : ">= 0") + ")");
      continue;
    }
    *k->value = v;
  }
  if (!errors.empty()) return Error{errors};
  return {};
}

}  // namespace magvis::io
