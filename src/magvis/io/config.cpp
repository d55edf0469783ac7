#include "magvis/io/config.hpp"

#include <yaml-cpp/yaml.h>

namespace magvis::io {

Result<mag::MainFieldOptions> readMainFieldOptions(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const std::exception& e) {
    return Error{path + ": cannot read YAML: " + e.what()};
  }
  mag::MainFieldOptions o;
  const YAML::Node m = root["magnetic_model"];
  if (!m) return o;
  if (!m.IsMap()) return Error{path + ": 'magnetic_model' must be a mapping"};
  for (const auto& kv : m) {
    const std::string key = kv.first.as<std::string>();
    const std::string where = path + ": magnetic_model." + key;
    try {
      if (key == "name") {
        o.name = kv.second.as<std::string>();
      } else if (key == "dir") {
        o.dir = kv.second.as<std::string>();
      } else if (key == "allow_dipole") {
        o.allow_dipole = kv.second.as<bool>();
      } else {
        return Error{where + ": unknown key (expected name, dir, allow_dipole)"};
      }
    } catch (const YAML::Exception&) {
      return Error{where + ": value '" + YAML::Dump(kv.second) + "' has the wrong type"};
    }
  }
  if (o.name.empty()) return Error{path + ": magnetic_model.name is empty"};
  return o;
}

}  // namespace magvis::io
