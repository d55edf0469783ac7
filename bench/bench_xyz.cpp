// Survey XYZ conversion throughput (io/xyz_convert.hpp) on a generated file of
// SGL's shape: 70 columns of 10-to-17-digit numbers with some dummies, several
// lines, MAGVIS_XYZ_MB megabytes (default 1024). Baseline in the same run:
// reading the same file through stdio alone (what any converter must pay), so
// the ratio says how much of the cost is the parsing and the HDF5 output.
//   build-bench/bench/bench_xyz --benchmark_min_time=1
// The file is written once into $TMPDIR (or /tmp) and removed at the end.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>

#include "magvis/io/xyz_convert.hpp"

namespace {

namespace fs = std::filesystem;

fs::path tmpDir() {
  const char* t = std::getenv("TMPDIR");
  return fs::path(t && *t ? t : "/tmp");
}

const std::string& xyzFile() {
  static const std::string path = [] {
    const char* mb_env = std::getenv("MAGVIS_XYZ_MB");
    const double mb = mb_env ? std::atof(mb_env) : 1024.0;
    const std::string p = (tmpDir() / ("magvis_bench_" + std::to_string(::getpid()) + ".xyz")).string();
    std::FILE* f = std::fopen(p.c_str(), "w");
    std::fprintf(f, "/ generated for bench_xyz\n/ LINE FLIGHT TIME LAT LONG BARO COMPMAG1 UNCOMPMAG1");
    for (int k = 0; k < 62; ++k) std::fprintf(f, " C%02d", k);
    std::fputc('\n', f);
    std::mt19937_64 rng(1);
    std::uniform_real_distribution<double> u(-1e5, 1e5);
    const auto target = static_cast<long>(mb * 1e6);
    double t = 1.5e9;
    for (long row = 0; std::ftell(f) < target; ++row) {
      t += 0.1;
      std::fprintf(f, "%.2f 1003 %.1f %.9f %.9f %.2f %.3f %.3f", 1003.01 + static_cast<double>(row / 100000) * 0.01, t,
                   39.1 + 1e-7 * static_cast<double>(row % 1000), -95.2, 300.0 + u(rng) * 1e-3, 52000 + u(rng) * 1e-2,
                   52100 + u(rng) * 1e-2);
      for (int k = 0; k < 62; ++k) {
        if ((row + k) % 97 == 0)
          std::fputs(" *", f);
        else
          std::fprintf(f, " %.10g", u(rng));
      }
      std::fputc('\n', f);
    }
    std::fclose(f);
    std::atexit([] { std::remove(xyzFile().c_str()); });
    return p;
  }();
  return path;
}

void BM_ReadOnly(benchmark::State& state) {
  const std::string& p = xyzFile();
  std::vector<char> buf(std::size_t{8} << 20);
  std::size_t total = 0;
  for (auto _ : state) {
    std::FILE* f = std::fopen(p.c_str(), "rb");
    std::size_t n = 0, lines = 0;
    while ((n = std::fread(buf.data(), 1, buf.size(), f)) > 0) {
      total += n;
      for (std::size_t i = 0; i < n; ++i) lines += buf[i] == '\n';
    }
    std::fclose(f);
    benchmark::DoNotOptimize(lines);
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(total));
}
BENCHMARK(BM_ReadOnly)->Unit(benchmark::kSecond)->Iterations(1);

void BM_ConvertXyz(benchmark::State& state) {
  const std::string& p = xyzFile();
  const std::string out = p + ".h5";
  std::uint64_t total = 0, rows = 0;
  for (auto _ : state) {
    auto r = magvis::io::convertXyz(p, out);
    if (!r) {
      state.SkipWithError(r.error().message.c_str());
      return;
    }
    total += r->bytes;
    rows = r->rows;
  }
  std::remove(out.c_str());
  state.SetBytesProcessed(static_cast<std::int64_t>(total));
  state.counters["rows"] = static_cast<double>(rows);
}
BENCHMARK(BM_ConvertXyz)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
