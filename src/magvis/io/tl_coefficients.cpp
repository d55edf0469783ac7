#include "magvis/io/tl_coefficients.hpp"

#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <set>
#include <sstream>

namespace magvis::io {

namespace {

constexpr const char* kFormat = "magvis-tolles-lawson";
constexpr int kVersion = 1;

std::string g17(double v) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", v);
  return b;
}

std::string quoted(const std::string& s) {
  std::string o = "\"";
  for (char ch : s) {
    if (ch == '"' || ch == '\\') o += '\\';
    o += ch;
  }
  return o + "\"";
}

// Walks a mapping, refusing keys not in `known`.
Result<void> onlyKeys(const YAML::Node& n, const std::string& where, const std::set<std::string>& known) {
  if (!n.IsMap()) return Error{where + " must be a mapping"};
  for (const auto& kv : n) {
    const std::string k = kv.first.as<std::string>();
    if (!known.count(k)) {
      std::string list;
      for (const auto& s : known) list += (list.empty() ? "" : ", ") + s;
      return Error{where + "." + k + ": unknown key (expected " + list + ")"};
    }
  }
  return {};
}

template <typename T>
Result<T> get(const YAML::Node& parent, const std::string& key, const std::string& where) {
  const YAML::Node n = parent[key];
  if (!n) return Error{where + "." + key + ": missing"};
  try {
    return n.as<T>();
  } catch (const YAML::Exception&) {
    return Error{where + "." + key + ": value '" + YAML::Dump(n) + "' has the wrong type"};
  }
}

}  // namespace

Result<void> writeTlCoefficients(const std::string& path, const TlCoefficientFile& c) {
  const auto names = mag::tlColumnNames(c.model.terms);
  if (static_cast<Eigen::Index>(names.size()) != c.fit.coef.size())
    return Error{path + ": " + std::to_string(c.fit.coef.size()) + " coefficients for " +
                 std::to_string(names.size()) + " columns"};
  std::ostringstream s;
  s << "# Tolles-Lawson aircraft compensation coefficients (magvis calibrate)\n";
  s << "format: " << kFormat << "\n";
  s << "version: " << kVersion << "\n";
  s << "created_utc: " << quoted(c.created_utc) << "\n";
  s << "source:\n  file: " << quoted(c.source_file) << "\n  segment_s: [" << g17(c.segment_start_s) << ", "
    << g17(c.segment_end_s) << "]\n";
  s << "sensors:\n  vector: " << quoted(c.vector_sensor) << "\n  scalar: " << quoted(c.scalar_sensor)
    << "\n  total_field: " << (c.use_scalar_as_bt ? "scalar" : "vector") << "\n";
  s << "model:\n  terms: [";
  const auto terms = mag::tlTermNames(c.model.terms);
  for (std::size_t i = 0; i < terms.size(); ++i) s << (i ? ", " : "") << terms[i];
  s << "]\n  derivative: " << mag::toString(c.model.derivative) << "\n  bt_scale_nT: " << g17(c.model.bt_scale_nT)
    << "\n  rate_Hz: " << g17(c.rate_Hz) << "\n";
  const mag::TlFit& f = c.fit;
  s << "fit:\n  lambda: " << g17(c.lambda) << "\n  band_Hz: [" << g17(c.band.pass1_Hz) << ", "
    << g17(c.band.pass2_Hz) << "]\n  poles: " << c.band.poles << "\n  trim_samples: " << c.trim
    << "\n  samples: " << f.samples << "\n  samples_fitted: " << f.samples_fitted
    << "\n  condition_number: " << g17(f.condition_number)
    << "\n  condition_number_excited: " << g17(f.condition_number_excited) << "\n  residual_std_nT: " << g17(f.residual_std_nT)
    << "\n  std_before_nT: " << g17(f.std_before_nT) << "\n  std_after_nT: " << g17(f.std_after_nT)
    << "\n  improvement_ratio: " << g17(f.improvement_ratio) << "\n";
  s << "coefficients:\n";
  for (std::size_t i = 0; i < names.size(); ++i)
    s << "  - {column: " << quoted(names[i]) << ", value: " << g17(f.coef[static_cast<Eigen::Index>(i)]) << "}\n";
  std::ofstream out(path);
  if (!out) return Error{path + ": cannot open for writing"};
  out << s.str();
  out.close();
  if (!out) return Error{path + ": write failed"};
  return {};
}

Result<TlCoefficientFile> readTlCoefficients(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const std::exception& e) {
    return Error{path + ": cannot read YAML: " + e.what()};
  }
  const std::string w = path + ": ";
  if (auto r = onlyKeys(root, path, {"format", "version", "created_utc", "source", "sensors", "model", "fit",
                                     "coefficients"});
      !r)
    return r.error();
  TlCoefficientFile c;
  auto format = get<std::string>(root, "format", path);
  if (!format) return format.error();
  if (*format != kFormat) return Error{w + "format: '" + *format + "' is not " + kFormat};
  auto version = get<int>(root, "version", path);
  if (!version) return version.error();
  if (*version != kVersion)
    return Error{w + "version: " + std::to_string(*version) + " is not supported (this magvis reads version " +
                 std::to_string(kVersion) + ")"};
  c.version = *version;
  auto created = get<std::string>(root, "created_utc", path);
  if (!created) return created.error();
  c.created_utc = *created;

  if (const YAML::Node src = root["source"]) {
    if (auto r = onlyKeys(src, path + ": source", {"file", "segment_s"}); !r) return r.error();
    auto file = get<std::string>(src, "file", path + ": source");
    if (!file) return file.error();
    c.source_file = *file;
    auto seg = get<std::vector<double>>(src, "segment_s", path + ": source");
    if (!seg) return seg.error();
    if (seg->size() != 2) return Error{w + "source.segment_s must hold [start, end]"};
    c.segment_start_s = (*seg)[0];
    c.segment_end_s = (*seg)[1];
  }

  const YAML::Node sensors = root["sensors"];
  if (!sensors) return Error{w + "sensors: missing"};
  if (auto r = onlyKeys(sensors, path + ": sensors", {"vector", "scalar", "total_field"}); !r) return r.error();
  auto vec = get<std::string>(sensors, "vector", path + ": sensors");
  auto sca = get<std::string>(sensors, "scalar", path + ": sensors");
  auto tf = get<std::string>(sensors, "total_field", path + ": sensors");
  if (!vec) return vec.error();
  if (!sca) return sca.error();
  if (!tf) return tf.error();
  if (*tf != "vector" && *tf != "scalar")
    return Error{w + "sensors.total_field: '" + *tf + "' (expected vector or scalar)"};
  c.vector_sensor = *vec;
  c.scalar_sensor = *sca;
  c.use_scalar_as_bt = *tf == "scalar";

  const YAML::Node model = root["model"];
  if (!model) return Error{w + "model: missing"};
  if (auto r = onlyKeys(model, path + ": model", {"terms", "derivative", "bt_scale_nT", "rate_Hz"}); !r)
    return r.error();
  auto terms = get<std::vector<std::string>>(model, "terms", path + ": model");
  if (!terms) return terms.error();
  auto t = mag::parseTlTerms(*terms);
  if (!t) return Error{w + "model.terms: " + t.error().message};
  c.model.terms = *t;
  auto der = get<std::string>(model, "derivative", path + ": model");
  if (!der) return der.error();
  auto d = mag::parseTlDerivative(*der);
  if (!d) return Error{w + "model.derivative: " + d.error().message};
  c.model.derivative = *d;
  auto scale = get<double>(model, "bt_scale_nT", path + ": model");
  if (!scale) return scale.error();
  if (!(*scale > 0.0)) return Error{w + "model.bt_scale_nT: " + g17(*scale) + " must be > 0"};
  c.model.bt_scale_nT = *scale;
  auto rate = get<double>(model, "rate_Hz", path + ": model");
  if (!rate) return rate.error();
  if (!(*rate > 0.0) || !std::isfinite(*rate)) return Error{w + "model.rate_Hz: " + g17(*rate) + " must be > 0"};
  c.rate_Hz = *rate;

  const YAML::Node fit = root["fit"];
  if (!fit) return Error{w + "fit: missing"};
  if (auto r = onlyKeys(fit, path + ": fit",
                        {"lambda", "band_Hz", "poles", "trim_samples", "samples", "samples_fitted",
                         "condition_number", "condition_number_excited", "residual_std_nT", "std_before_nT", "std_after_nT",
                         "improvement_ratio"});
      !r)
    return r.error();
  const std::string fw = path + ": fit";
  auto lambda = get<double>(fit, "lambda", fw);
  auto band = get<std::vector<double>>(fit, "band_Hz", fw);
  auto poles = get<int>(fit, "poles", fw);
  auto trim = get<int>(fit, "trim_samples", fw);
  auto samples = get<std::size_t>(fit, "samples", fw);
  auto fitted = get<std::size_t>(fit, "samples_fitted", fw);
  auto cond = get<double>(fit, "condition_number", fw);
  auto cond_x = get<double>(fit, "condition_number_excited", fw);
  auto res = get<double>(fit, "residual_std_nT", fw);
  auto before = get<double>(fit, "std_before_nT", fw);
  auto after = get<double>(fit, "std_after_nT", fw);
  auto ratio = get<double>(fit, "improvement_ratio", fw);
  for (const Error* e : {lambda ? nullptr : &lambda.error(), band ? nullptr : &band.error(),
                         poles ? nullptr : &poles.error(), trim ? nullptr : &trim.error(),
                         samples ? nullptr : &samples.error(), fitted ? nullptr : &fitted.error(),
                         cond ? nullptr : &cond.error(), cond_x ? nullptr : &cond_x.error(), res ? nullptr : &res.error(),
                         before ? nullptr : &before.error(), after ? nullptr : &after.error(),
                         ratio ? nullptr : &ratio.error()})
    if (e) return *e;
  if (band->size() != 2) return Error{w + "fit.band_Hz must hold [pass1, pass2]"};
  c.lambda = *lambda;
  c.band = mag::BandOptions{(*band)[0], (*band)[1], c.rate_Hz, *poles};
  c.trim = *trim;
  c.fit.samples = *samples;
  c.fit.samples_fitted = *fitted;
  c.fit.condition_number = *cond;
  c.fit.condition_number_excited = *cond_x;
  c.fit.residual_std_nT = *res;
  c.fit.std_before_nT = *before;
  c.fit.std_after_nT = *after;
  c.fit.improvement_ratio = *ratio;
  c.fit.model = c.model;

  const YAML::Node coefs = root["coefficients"];
  if (!coefs || !coefs.IsSequence()) return Error{w + "coefficients: missing or not a list"};
  const auto names = mag::tlColumnNames(c.model.terms);
  if (coefs.size() != names.size())
    return Error{w + "coefficients: " + std::to_string(coefs.size()) + " entries, but the terms give " +
                 std::to_string(names.size()) + " columns"};
  c.fit.coef.resize(static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) {
    const std::string where = path + ": coefficients[" + std::to_string(i) + "]";
    const YAML::Node e = coefs[i];
    if (auto r = onlyKeys(e, where, {"column", "value"}); !r) return r.error();
    auto col = get<std::string>(e, "column", where);
    auto val = get<double>(e, "value", where);
    if (!col) return col.error();
    if (!val) return val.error();
    if (*col != names[i])
      return Error{where + ".column: '" + *col + "', expected '" + names[i] + "' for these terms"};
    if (!std::isfinite(*val)) return Error{where + ".value: " + g17(*val) + " is not finite"};
    c.fit.coef[static_cast<Eigen::Index>(i)] = *val;
  }
  return c;
}

}  // namespace magvis::io
