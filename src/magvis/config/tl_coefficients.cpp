#include "magvis/config/tl_coefficients.hpp"

#include <cstdint>
#include <fstream>
#include <sstream>
#include <vector>

#include "magvis/config/schema.hpp"
#include "magvis/core/partial_file.hpp"

namespace magvis::config {

namespace {

constexpr const char* kFormat = "magvis-tolles-lawson";
constexpr int kVersion = 1;

// The file's sections as they are written; filled by the schema, then
// checked against each other and turned into a TlCoefficientFile.
struct Header {
  std::string format;
  int version = 0;
  std::string created_utc;
};
struct SourceSection {
  std::string file;
  std::vector<double> segment_s;
};
struct SensorsSection {
  std::string vector;
  std::string scalar;
  bool scalar_total_field = false;
};
struct ModelSection {
  std::vector<std::string> terms;
  std::string derivative;
  double bt_scale_nT = 0.0;
  double rate_Hz = 0.0;
};
struct FitSection {
  double lambda = 0.0;
  std::vector<double> band_Hz;
  int poles = 0;
  int trim_samples = 0;
  std::uint64_t samples = 0;
  std::uint64_t samples_fitted = 0;
  double condition_number = 0.0;
  double condition_number_excited = 0.0;
  double residual_std_nT = 0.0;
  double std_before_nT = 0.0;
  double std_after_nT = 0.0;
  double improvement_ratio = 0.0;
};
struct LevelSection {
  double offset_nT = 0.0;
  std::uint64_t samples = 0;
  std::string map;
};
struct CoefficientEntry {
  std::string column;
  double value = 0.0;
};

const Fields<Header>& headerFields() {
  using S = Header;
  static const Fields<S> f{{"format", &S::format}, {"version", &S::version}, {"created_utc", &S::created_utc}};
  return f;
}

const Fields<SourceSection>& sourceFields() {
  using S = SourceSection;
  static const Fields<S> f{{"file", &S::file}, {"segment_s", &S::segment_s, kAny, 2}};
  return f;
}

const Fields<SensorsSection>& sensorsFields() {
  using S = SensorsSection;
  static const Fields<S> f{
      {"vector", &S::vector},
      {"scalar", &S::scalar},
      choice<S, bool>("total_field", &S::scalar_total_field, {{false, "vector"}, {true, "scalar"}}),
  };
  return f;
}

const Fields<ModelSection>& modelFields() {
  using S = ModelSection;
  static const Fields<S> f{
      {"terms", &S::terms},
      {"derivative", &S::derivative},
      {"bt_scale_nT", &S::bt_scale_nT, kPositive},
      {"rate_Hz", &S::rate_Hz, kPositive},
  };
  return f;
}

const Fields<FitSection>& fitFields() {
  using S = FitSection;
  static const Fields<S> f{
      {"lambda", &S::lambda, kNonNegative},
      {"band_Hz", &S::band_Hz, kAny, 2},
      {"poles", &S::poles, kAtLeastOne},
      {"trim_samples", &S::trim_samples, kNonNegative},
      {"samples", &S::samples},
      {"samples_fitted", &S::samples_fitted},
      {"condition_number", &S::condition_number},
      {"condition_number_excited", &S::condition_number_excited},
      {"residual_std_nT", &S::residual_std_nT},
      {"std_before_nT", &S::std_before_nT},
      {"std_after_nT", &S::std_after_nT},
      {"improvement_ratio", &S::improvement_ratio},
  };
  return f;
}

const Fields<LevelSection>& levelFields() {
  using S = LevelSection;
  static const Fields<S> f{{"offset_nT", &S::offset_nT}, {"samples", &S::samples}, {"map", &S::map}};
  return f;
}

const Fields<CoefficientEntry>& coefficientFields() {
  using S = CoefficientEntry;
  static const Fields<S> f{{"column", &S::column}, {"value", &S::value}};
  return f;
}

}  // namespace

Result<void> writeTlCoefficients(const std::string& path, const TlCoefficientFile& c) {
  const auto names = mag::tlColumnNames(c.model.terms);
  if (static_cast<Eigen::Index>(names.size()) != c.fit.coef.size())
    return Error{path + ": " + std::to_string(c.fit.coef.size()) + " coefficients for " + std::to_string(names.size()) +
                 " columns"};
  const auto g17 = exactNumber;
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
  s << "fit:\n  lambda: " << g17(c.lambda) << "\n  band_Hz: [" << g17(c.band.pass1_Hz) << ", " << g17(c.band.pass2_Hz)
    << "]\n  poles: " << c.band.poles << "\n  trim_samples: " << c.trim << "\n  samples: " << f.samples
    << "\n  samples_fitted: " << f.samples_fitted << "\n  condition_number: " << g17(f.condition_number)
    << "\n  condition_number_excited: " << g17(f.condition_number_excited)
    << "\n  residual_std_nT: " << g17(f.residual_std_nT) << "\n  std_before_nT: " << g17(f.std_before_nT)
    << "\n  std_after_nT: " << g17(f.std_after_nT) << "\n  improvement_ratio: " << g17(f.improvement_ratio) << "\n";
  s << "coefficients:\n";
  for (std::size_t i = 0; i < names.size(); ++i)
    s << "  - {column: " << quoted(names[i]) << ", value: " << g17(f.coef[static_cast<Eigen::Index>(i)]) << "}\n";
  if (c.level)
    s << "level:\n  offset_nT: " << g17(c.level->offset_nT) << "\n  samples: " << c.level->samples
      << "\n  map: " << quoted(c.level->map) << "\n";
  return writeFileAtomically(path, s.str());
}

Result<TlCoefficientFile> readTlCoefficients(const std::string& path) {
  auto text = readText(path, "Tolles-Lawson coefficient file");
  if (!text) return text.error();
  auto root = parseYaml(*text, path);
  if (!root) return root.error();
  Reader r(path);
  Header header;
  SourceSection source;
  SensorsSection sensors;
  ModelSection model;
  FitSection fit;
  std::vector<CoefficientEntry> coefs;
  LevelSection level;
  bool has_source = false, has_level = false;
  try {
    std::vector<Reader::Key> keys;
    r.addFields(keys, header, headerFields(), true);
    keys.push_back({"source", [&](const YAML::Node& v, const std::string& p) {
                      has_source = true;
                      r.readSection(v, p, source, sourceFields(), true);
                    }});
    keys.push_back({"level", [&](const YAML::Node& v, const std::string& p) {
                      has_level = true;
                      r.readSection(v, p, level, levelFields(), true);
                    }});
    keys.push_back(r.section("sensors", sensors, sensorsFields(), true, true));
    keys.push_back(r.section("model", model, modelFields(), true, true));
    keys.push_back(r.section("fit", fit, fitFields(), true, true));
    keys.push_back({"coefficients",
                    [&](const YAML::Node& v, const std::string& p) {
                      if (!v.IsSequence()) {
                        r.fail(p, show(v) + " is not a list of {column, value}");
                        return;
                      }
                      coefs.assign(v.size(), CoefficientEntry{});
                      for (std::size_t i = 0; i < v.size(); ++i) {
                        r.readSection(v[i], p + "[" + std::to_string(i) + "]", coefs[i], coefficientFields(), true);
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

  // Checks between keys; a key already rejected is not checked again.
  if (r.good("format") && header.format != kFormat) r.fail("format", "'" + header.format + "' is not " + kFormat);
  if (r.good("version") && header.version != kVersion)
    r.fail("version", std::to_string(header.version) + " is not supported (this magvis reads version " +
                          std::to_string(kVersion) + ")");
  TlCoefficientFile c;
  c.version = kVersion;
  bool terms_ok = false;
  if (r.good("model.terms") && r.good("model")) {
    if (auto t = mag::parseTlTerms(model.terms)) {
      c.model.terms = *t;
      terms_ok = true;
    } else {
      r.fail("model.terms", t.error().message);
    }
  }
  if (r.good("model.derivative") && r.good("model")) {
    if (auto d = mag::parseTlDerivative(model.derivative)) {
      c.model.derivative = *d;
    } else {
      r.fail("model.derivative", d.error().message);
    }
  }
  const auto names = terms_ok ? mag::tlColumnNames(c.model.terms) : std::vector<std::string>{};
  if (terms_ok && r.good("coefficients")) {
    if (coefs.size() != names.size()) {
      r.fail("coefficients", std::to_string(coefs.size()) + " entries, but the terms give " +
                                 std::to_string(names.size()) + " columns");
    } else {
      for (std::size_t i = 0; i < names.size(); ++i) {
        const std::string p = "coefficients[" + std::to_string(i) + "].column";
        if (r.good(p) && coefs[i].column != names[i])
          r.fail(p, "'" + coefs[i].column + "', expected '" + names[i] + "' for these terms");
      }
    }
  }
  if (!r.ok()) return r.error();

  c.created_utc = header.created_utc;
  if (has_source) {
    c.source_file = source.file;
    c.segment_start_s = source.segment_s[0];
    c.segment_end_s = source.segment_s[1];
  }
  c.vector_sensor = sensors.vector;
  c.scalar_sensor = sensors.scalar;
  c.use_scalar_as_bt = sensors.scalar_total_field;
  c.model.bt_scale_nT = model.bt_scale_nT;
  c.rate_Hz = model.rate_Hz;
  c.lambda = fit.lambda;
  c.band = mag::BandOptions{fit.band_Hz[0], fit.band_Hz[1], c.rate_Hz, fit.poles};
  c.trim = fit.trim_samples;
  c.fit.samples = fit.samples;
  c.fit.samples_fitted = fit.samples_fitted;
  c.fit.condition_number = fit.condition_number;
  c.fit.condition_number_excited = fit.condition_number_excited;
  c.fit.residual_std_nT = fit.residual_std_nT;
  c.fit.std_before_nT = fit.std_before_nT;
  c.fit.std_after_nT = fit.std_after_nT;
  c.fit.improvement_ratio = fit.improvement_ratio;
  c.fit.model = c.model;
  c.fit.coef.resize(static_cast<Eigen::Index>(names.size()));
  for (std::size_t i = 0; i < names.size(); ++i) c.fit.coef[static_cast<Eigen::Index>(i)] = coefs[i].value;
  if (has_level) c.level = TlLevel{level.offset_nT, level.samples, level.map};
  return c;
}

}  // namespace magvis::config
