#pragma once
// Runs GMT's `grdfft -C<dz>` (an independent implementation of upward
// continuation) on a grid, for cross-checks and benchmarks. Needs the `gmt`
// program (Debian package gmt); files go to `workdir`.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

namespace magvis::test {

inline bool gmtAvailable() { return std::system("gmt --version > /dev/null 2>&1") == 0; }

/// Upward-continues `v` (ny×nx row-major, row 0 south, spacing d [m]) by dz [m]
/// with GMT defaults (plane removed, edge-point-symmetric extension, taper).
/// `seconds` receives the wall time of the grdfft call alone. Empty on failure.
inline std::vector<double> gmtUpward(const std::vector<double>& v, int ny, int nx, double d, double dz,
                                     const std::string& workdir, double* seconds = nullptr) {
  const std::string raw = workdir + "/gmt_in.bin", in = workdir + "/gmt_in.nc", out = workdir + "/gmt_out.nc",
                    back = workdir + "/gmt_out.bin";
  std::ofstream(raw, std::ios::binary)
      .write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(double)));
  char region[160];
  std::snprintf(region, sizeof region, "-R0/%.17g/0/%.17g -I%.17g", (nx - 1) * d, (ny - 1) * d, d);
  const std::string to_grid = "gmt xyz2grd " + raw + " -ZBLd " + region + " -G" + in + "=nd";
  if (std::system(to_grid.c_str()) != 0) return {};
  char cont[64];
  std::snprintf(cont, sizeof cont, " -C%.17g", dz);
  const std::string fft = "gmt grdfft " + in + cont + " -G" + out + "=nd";
  const auto t0 = std::chrono::steady_clock::now();
  if (std::system(fft.c_str()) != 0) return {};
  const auto t1 = std::chrono::steady_clock::now();
  if (seconds) *seconds = std::chrono::duration<double>(t1 - t0).count();
  const std::string from_grid = "gmt grd2xyz " + out + " -ZBLd > " + back;
  if (std::system(from_grid.c_str()) != 0) return {};
  std::vector<double> r(v.size());
  std::ifstream f(back, std::ios::binary);
  f.read(reinterpret_cast<char*>(r.data()), static_cast<std::streamsize>(r.size() * sizeof(double)));
  if (!f) return {};
  return r;
}

/// Grids scattered points (x, y [m], v) by GMT's minimum curvature: `blockmean`
/// to one mean per node, then `surface -T0` on the node grid 0 .. (nx-1)·cell
/// by 0 .. (ny-1)·cell. Row-major from the south (ny×nx), empty on failure.
/// `seconds` receives the wall time of blockmean and surface together.
inline std::vector<double> gmtSurface(const std::vector<double>& x, const std::vector<double>& y,
                                      const std::vector<double>& v, int ny, int nx, double cell,
                                      const std::string& workdir, double* seconds = nullptr,
                                      const std::string& extra = "") {
  const std::string raw = workdir + "/gmt_pts.bin", out = workdir + "/gmt_surface.nc",
                    back = workdir + "/gmt_surface.bin";
  {
    std::ofstream f(raw, std::ios::binary);
    for (std::size_t k = 0; k < v.size(); ++k) {
      const double r[3] = {x[k], y[k], v[k]};
      f.write(reinterpret_cast<const char*>(r), sizeof r);
    }
  }
  char region[160];
  std::snprintf(region, sizeof region, " -R0/%.17g/0/%.17g -I%.17g", (nx - 1) * cell, (ny - 1) * cell, cell);
  const std::string cmd = "gmt blockmean " + raw + " -bi3d -bo3d" + region + " | gmt surface -bi3d -T0" + region + " " +
                          extra + " -G" + out + "=nd";
  const auto t0 = std::chrono::steady_clock::now();
  if (std::system(cmd.c_str()) != 0) return {};
  const auto t1 = std::chrono::steady_clock::now();
  if (seconds) *seconds = std::chrono::duration<double>(t1 - t0).count();
  const std::string from_grid = "gmt grd2xyz " + out + " -ZBLd > " + back;
  if (std::system(from_grid.c_str()) != 0) return {};
  std::vector<double> r(static_cast<std::size_t>(ny) * static_cast<std::size_t>(nx));
  std::ifstream f(back, std::ios::binary);
  f.read(reinterpret_cast<char*>(r.data()), static_cast<std::streamsize>(r.size() * sizeof(double)));
  if (!f) return {};
  return r;
}

}  // namespace magvis::test
