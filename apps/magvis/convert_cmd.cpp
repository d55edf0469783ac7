// `magvis convert FLIGHT.xyz -o FLIGHT.h5`: a survey XYZ file (Geosoft Oasis
// montaj ASCII, as SGL delivers) into the MagNav.jl flat layout in HDF5
// (io/xyz_convert.hpp), streaming.
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_util.hpp"
#include "magvis/core/format.hpp"
#include "magvis/io/xyz_convert.hpp"
#include "stop_signals.hpp"
#include "subcommands.hpp"

namespace magvis::app {

void addConvert(CLI::App& app) {
  struct Args {
    std::string in, out, lines;
    bool quiet = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "convert",
      "Convert a survey XYZ file (Geosoft Oasis montaj ASCII, the format SGL delivers) to the MagNav.jl flat\n"
      "layout in HDF5, streaming (constant memory). Comment lines start with /, the last one before the data\n"
      "names the columns, * is a dummy (NaN). SGL's column names become MagNav.jl's field names (TIME -> tt,\n"
      "COMPMAG1 -> mag_1_c, FLUXB_X -> flux_b_x, ...; docs/file-formats.md), others their own lower-case names.\n"
      "A bad line stops the conversion with its number; the output appears only when complete (written as\n"
      "OUT.partial, then renamed). SIGINT/SIGTERM stop it: the rows so far stay in OUT.partial (valid HDF5,\n"
      "root attribute complete = 0), an earlier OUT is left as it was, exit status 3.");
  cmd->add_option("XYZ", a->in, "Input XYZ file")->required();
  cmd->add_option("-o,--out", a->out, "Output HDF5 file")->required();
  cmd->add_option("--lines", a->lines, "Only these lines, comma separated (e.g. 1003.02,1003.04)");
  cmd->add_flag("-q,--quiet", a->quiet, "Print nothing on success");
  cmd->callback([a] {
    io::XyzOptions o;
    for (std::size_t s = 0; !a->lines.empty() && s <= a->lines.size();) {
      const std::size_t c = a->lines.find(',', s);
      o.lines.push_back(a->lines.substr(s, c == std::string::npos ? std::string::npos : c - s));
      if (c == std::string::npos) break;
      s = c + 1;
    }
    const auto t0 = std::chrono::steady_clock::now();
    StopSignals signals;
    o.stop = StopSignals::predicate();
    auto r = io::convertXyz(a->in, a->out, o);
    if (!r) fail("convert", r.error().message);
    if (!r->complete)
      interrupted("convert",
                  format("stopped after %llu rows; wrote them to %s (valid HDF5, root attributes complete = 0 "
                         "and interrupted); %s not replaced",
                         static_cast<unsigned long long>(r->rows), r->written.c_str(), a->out.c_str()));
    if (a->quiet) return;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("wrote %s: %llu rows, %zu columns, lines", a->out.c_str(), static_cast<unsigned long long>(r->rows),
                r->columns.size());
    for (const std::string& l : r->lines) std::printf(" %s", l.c_str());
    std::printf("\n%llu dummies (*) as NaN; %llu rows of other lines skipped; %.1f MB in %.2f s (%.0f MB/s)\n",
                static_cast<unsigned long long>(r->dummies), static_cast<unsigned long long>(r->rows_skipped),
                static_cast<double>(r->bytes) / 1e6, wall, static_cast<double>(r->bytes) / 1e6 / wall);
  });
}

}  // namespace magvis::app
