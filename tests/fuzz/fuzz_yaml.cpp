// libFuzzer entry: any bytes as YAML through every YAML reader of the
// configuration module but the Tolles-Lawson one (fuzz_tl): a scenario, a run
// configuration (parseRunConfig), a filter configuration (readFilterConfig)
// and the magnetic model section (readMainFieldOptions). A scenario or a run
// configuration that reads must write (scenarioToYaml, runConfigToYaml) to
// YAML that reads again. Seeds: fuzz_seeds yaml (the repository's scenarios
// and configurations are good ones too).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "fuzz_support.hpp"
#include "magvis/config/filter_config.hpp"
#include "magvis/config/main_field_config.hpp"
#include "magvis/config/run_config.hpp"
#include "magvis/config/scenario_file.hpp"

namespace {

template <typename T>
void mustReadAgain(const magvis::Result<T>& r, const char* what, const std::string& yaml) {
  if (r) return;
  std::fprintf(stderr, "%s written by magvis does not read back: %s\n--- YAML\n%s\n", what, r.error().message.c_str(),
               yaml.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace magvis;
  const std::string text(reinterpret_cast<const char*>(data), size);
  auto s = config::parseScenario(text, "fuzz.yaml");
  fuzz::checkError(s);
  if (s) {
    const std::string y = config::scenarioToYaml(*s);
    mustReadAgain(config::parseScenario(y, "written"), "a scenario", y);
  }
  auto c = config::parseRunConfig(text, "fuzz.yaml");
  fuzz::checkError(c);
  if (c) {
    const std::string y = config::runConfigToYaml(*c);
    mustReadAgain(config::parseRunConfig(y, "written"), "a run configuration", y);
  }
  const std::string p = fuzz::writeScratch("config.yaml", data, size);
  engine::NavigatorOptions o;
  fuzz::checkError(config::readFilterConfig(p, o));
  fuzz::checkError(config::readMainFieldOptions(p));
  return 0;
}
