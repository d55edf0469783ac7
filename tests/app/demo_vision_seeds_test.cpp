// The vision acceptance over 20 seeds: `magvis demo --seed S` for S = 1..20
// on the default scenario (the camera's world another epoch of its
// reference, over hills; docs/vision.md), two flights at a time, with the
// ideal world's figures (scenarios/ideal.yaml, the same seeds) as a second
// test beside it. Figures are pooled over the seeds (frames, fixes and
// wrong fixes summed; the fix error's 1σ and the NEES(2) weighted by the
// fixes of each seed), and the mag + vision DRMS is asserted seed by seed.
// Each flight takes 3-5 minutes: the pair of tests is `slow`.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "support/run_magvis.hpp"

namespace magvis {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kSeeds = 20;

struct Seed {
  int seed = 0;
  bool ok = false;
  std::string error;
  double land_frames = 0, land_accepted = 0, featureless_frames = 0, featureless_accepted = 0;
  double fixes = 0, sigma_h_m = 0, nees2 = 0, wrong = 0, drms_m = 0, mag_only_drms_m = 0, anees = 0;
};

// The figures of one finished flight, from its summary.json.
Seed read(int seed, const std::string& dir) {
  Seed s;
  s.seed = seed;
  const std::string text = test::slurp(dir + "/summary.json");
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.contains("vision")) {
    s.error = dir + "/summary.json: not a finished run";
    return s;
  }
  const json& v = j["vision"];
  s.land_frames = v["over_textured_land"]["frames"];
  s.land_accepted = v["over_textured_land"]["accepted"];
  s.featureless_frames = v["featureless"]["frames"];
  s.featureless_accepted = v["featureless"]["accepted"];
  s.fixes = v["fix_error"]["fixes"];
  s.sigma_h_m = v["fix_error"]["sigma_h_m"];
  s.nees2 = v["fix_error"]["mean_nees2"];
  s.wrong = v["fix_error"]["wrong"];
  s.drms_m = j["drms_m"];
  s.mag_only_drms_m = j["mag_only"]["drms_m"];
  s.anees = j["nees_mean"];
  s.ok = j["aiding"] == "mag + vision" && j["complete"] == true;
  if (!s.ok) s.error = dir + ": not the mag + vision lane, or not complete";
  return s;
}

// Flies the seeds two at a time and returns their figures in seed order.
std::vector<Seed> fly(const std::string& scenario_args, const std::string& tag) {
  const std::string root = (fs::temp_directory_path() / ("magvis_demo_seeds_" + tag + "_" + std::to_string(::getpid())))
                               .string();
  fs::create_directories(root);
  std::vector<Seed> out(kSeeds);
  std::atomic<int> next{0};
  std::mutex print;
  auto worker = [&] {
    for (int k = next++; k < kSeeds; k = next++) {
      const int seed = k + 1;
      const std::string dir = root + "/s" + std::to_string(seed);
      const auto r = test::runMagvis("demo --no-report " + scenario_args + " --seed " + std::to_string(seed) + " -o '" +
                                     dir + "'");
      out[static_cast<std::size_t>(k)] = r.status == 0 ? read(seed, dir) : Seed{seed, false, r.output};
      const Seed& s = out[static_cast<std::size_t>(k)];
      std::lock_guard<std::mutex> l(print);
      std::printf("%s seed %2d: land %4.0f frames, availability %.3f; featureless %3.0f, accepted %.0f; fixes %4.0f, "
                  "1 sigma %.2f m, NEES(2) %.2f, wrong %.0f; DRMS mag + vision %.2f m (mag only %.2f), ANEES %.1f\n",
                  tag.c_str(), seed, s.land_frames, s.land_frames > 0 ? s.land_accepted / s.land_frames : 0.0,
                  s.featureless_frames, s.featureless_accepted, s.fixes, s.sigma_h_m, s.nees2, s.wrong, s.drms_m,
                  s.mag_only_drms_m, s.anees);
      std::fflush(stdout);
      if (s.ok) fs::remove_all(dir);
    }
  };
  std::thread a(worker), b(worker);
  a.join();
  b.join();
  fs::remove_all(root);
  return out;
}

struct Pooled {
  double land_frames = 0, land_accepted = 0, featureless_frames = 0, featureless_accepted = 0, fixes = 0, wrong = 0;
  double sigma_h_m = 0, nees2 = 0, max_drms_m = 0, mean_drms_m = 0, mean_mag_only_drms_m = 0, mean_anees = 0;
};

Pooled pool(const std::vector<Seed>& seeds, const std::string& tag) {
  Pooled p;
  double var = 0, nees = 0;
  for (const Seed& s : seeds) {
    EXPECT_TRUE(s.ok) << "seed " << s.seed << ": " << s.error;
    p.land_frames += s.land_frames;
    p.land_accepted += s.land_accepted;
    p.featureless_frames += s.featureless_frames;
    p.featureless_accepted += s.featureless_accepted;
    p.fixes += s.fixes;
    p.wrong += s.wrong;
    var += s.fixes * s.sigma_h_m * s.sigma_h_m;
    nees += s.fixes * s.nees2;
    p.max_drms_m = std::max(p.max_drms_m, s.drms_m);
    p.mean_drms_m += s.drms_m / kSeeds;
    p.mean_mag_only_drms_m += s.mag_only_drms_m / kSeeds;
    p.mean_anees += s.anees / kSeeds;
  }
  p.sigma_h_m = p.fixes > 0 ? std::sqrt(var / p.fixes) : NAN;
  p.nees2 = p.fixes > 0 ? nees / p.fixes : NAN;
  std::printf("%s, %d seeds: over textured land %.0f frames, availability %.4f; featureless %.0f frames, %.0f "
              "accepted; %.0f fixes, 1 sigma %.3f m per axis, NEES(2) %.3f, %.0f wrong (%.3f %%); DRMS mag + vision "
              "mean %.2f m, max %.2f m (mag only mean %.2f m); the filter's ANEES mean %.1f (9 dof)\n",
              tag.c_str(), kSeeds, p.land_frames, p.land_frames > 0 ? p.land_accepted / p.land_frames : 0.0,
              p.featureless_frames, p.featureless_accepted, p.fixes, p.sigma_h_m, p.nees2, p.wrong,
              p.fixes > 0 ? 100.0 * p.wrong / p.fixes : 0.0, p.mean_drms_m, p.max_drms_m, p.mean_mag_only_drms_m,
              p.mean_anees);
  return p;
}

// The acceptance, on the pooled figures; the DRMS for every seed.
void expectAcceptance(const std::vector<Seed>& seeds, const Pooled& p) {
  EXPECT_GE(p.land_frames, 1000.0 * kSeeds);
  EXPECT_GE(p.land_accepted / p.land_frames, 0.80);
  EXPECT_GE(p.featureless_frames, 100.0 * kSeeds);
  EXPECT_EQ(p.featureless_accepted, 0.0);  // none over water, forest or cloud
  EXPECT_LE(p.sigma_h_m, 3.0);
  EXPECT_GE(p.nees2, 1.0);
  EXPECT_LE(p.nees2, 3.0);
  EXPECT_LE(p.wrong, 0.005 * p.fixes);
  for (const Seed& s : seeds) EXPECT_LE(s.drms_m, 5.0) << "seed " << s.seed;
}

TEST(DemoVisionSeeds, TwentySeedsMeetTheAcceptance) {
  const std::vector<Seed> seeds = fly("", "honest");
  expectAcceptance(seeds, pool(seeds, "honest"));
}

// The ideal world (one epoch, flat ground, the map the truth), kept beside
// the honest one. Its own checks: nearly every frame over land located,
// no wrong fix, the fixes' covariance conservative (NEES(2) at most 3; it
// is far below 2 here, since their covariance carries the reference's
// georeferencing error and the terrain's, which this world does not have),
// the DRMS per seed. Over forest and water the camera's world is the
// reference itself, so a fix there is not wrong: the featureless frames'
// fixes are counted, not refused.
TEST(DemoVisionSeeds, IdealWorldBeside) {
  const std::vector<Seed> seeds = fly("--scenario '" MAGVIS_SOURCE_DIR "/scenarios/ideal.yaml'", "ideal");
  const Pooled p = pool(seeds, "ideal");
  EXPECT_GE(p.land_frames, 1000.0 * kSeeds);
  EXPECT_GE(p.land_accepted / p.land_frames, 0.95);
  EXPECT_LE(p.sigma_h_m, 1.0);
  EXPECT_LE(p.nees2, 3.0);
  EXPECT_EQ(p.wrong, 0.0);
  for (const Seed& s : seeds) EXPECT_LE(s.drms_m, 5.0) << "seed " << s.seed;
}

}  // namespace
}  // namespace magvis
