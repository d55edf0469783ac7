// The report of a run folder: the CSV files are read and checked here (columns
// by header name, every used cell a number), the KML is written here, and the
// plots are described in a gnuplot script that reads the CSV files itself.
#include "magvis/eval/report.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <string_view>
#include <system_error>

#include "magvis/core/partial_file.hpp"

namespace magvis::eval {

namespace {

namespace fs = std::filesystem;

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kAbsent = 0;  // Table::number of a column that is not in the file

// ---------------------------------------------------------------- CSV input

struct Column {
  std::string name;
  bool required = true;
};

// The requested columns of one CSV file, in the order requested.
struct Table {
  std::string path;
  std::vector<std::size_t> number;          // 1-based column number in the file; kAbsent when absent
  std::vector<std::vector<double>> values;  // one vector per requested column (empty when absent)
  std::size_t rows = 0;

  bool has(std::size_t k) const { return number[k] != kAbsent; }
  const std::vector<double>& operator[](std::size_t k) const { return values[k]; }
};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> splitCells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

// A decimal number as written by C++ streams ("nan", "-nan", "inf" included);
// the whole cell must be the number.
bool parseNumber(std::string_view s, double& v) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && end == s.data() + s.size();
}

std::string joinNames(const std::vector<std::string_view>& names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) s += ',';
    s += names[i];
  }
  return s;
}

Result<Table> readTable(const std::string& path, const std::vector<Column>& want) {
  std::ifstream in(path);
  if (!in) return Error{path + ": cannot be opened (" + std::strerror(errno) + ")"};
  std::string header;
  if (!std::getline(in, header) || trim(header).empty())
    return Error{path + ": empty file (expected a header line naming the columns)"};
  const std::vector<std::string_view> names = splitCells(header);

  Table t;
  t.path = path;
  for (const Column& c : want) {
    const auto it = std::find(names.begin(), names.end(), c.name);
    if (it == names.end() && c.required)
      return Error{path + ": no column '" + c.name + "' in the header (" + joinNames(names) + ")"};
    t.number.push_back(it == names.end() ? kAbsent : static_cast<std::size_t>(it - names.begin()) + 1);
    t.values.emplace_back();
  }

  std::string line;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (trim(line).empty()) continue;  // map.csv separates its lat rows by empty lines
    const std::vector<std::string_view> cells = splitCells(line);
    if (cells.size() != names.size())
      return Error{path + ": line " + std::to_string(line_no) + " has " + std::to_string(cells.size()) +
                   " cells, the header has " + std::to_string(names.size())};
    for (std::size_t k = 0; k < want.size(); ++k) {
      if (!t.has(k)) continue;
      double v = 0.0;
      const std::string_view cell = cells[t.number[k] - 1];
      if (!parseNumber(cell, v))
        return Error{path + ": line " + std::to_string(line_no) + ", column '" + want[k].name + "' (" +
                     std::to_string(t.number[k]) + "): '" + std::string(cell) + "' is not a number"};
      t.values[k].push_back(v);
    }
    ++t.rows;
  }
  if (in.bad()) return Error{path + ": read failed"};
  return t;
}

bool anyFinite(const std::vector<double>& v) {
  return std::any_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

// ---------------------------------------------------------------- geometry

struct Box {
  double lon0 = std::numeric_limits<double>::infinity(), lon1 = -std::numeric_limits<double>::infinity();
  double lat0 = std::numeric_limits<double>::infinity(), lat1 = -std::numeric_limits<double>::infinity();
  bool empty() const { return !(lon0 <= lon1 && lat0 <= lat1); }
  void add(double lon, double lat) {
    if (!std::isfinite(lon) || !std::isfinite(lat)) return;
    lon0 = std::min(lon0, lon);
    lon1 = std::max(lon1, lon);
    lat0 = std::min(lat0, lat);
    lat1 = std::max(lat1, lat);
  }
};

// map.csv as gnuplot will see it: a regular grid (lat rows of the same
// longitudes) is drawn as an image, anything else as coloured points.
struct MapInfo {
  bool regular = false;
  std::size_t n_lat = 0, n_lon = 0, masked = 0;
  double half_dlat = 0.0, half_dlon = 0.0;  // half a cell
  double abs_max_nT = 0.0;
  Box box;  // cell centres
};

MapInfo describeMap(const Table& m) {
  MapInfo info;
  const auto& lat = m[0];
  const auto& lon = m[1];
  const auto& a = m[2];
  for (std::size_t i = 0; i < m.rows; ++i) {
    info.box.add(lon[i], lat[i]);
    if (std::isfinite(a[i]))
      info.abs_max_nT = std::max(info.abs_max_nT, std::abs(a[i]));
    else
      ++info.masked;
  }
  // Rows: runs of one latitude.
  std::vector<std::size_t> row_start{0};
  for (std::size_t i = 1; i < m.rows; ++i)
    if (lat[i] != lat[i - 1]) row_start.push_back(i);
  const std::size_t n_rows = row_start.size();
  const std::size_t n_cols = n_rows > 1 ? row_start[1] : m.rows;
  if (m.rows < 4 || n_rows < 2 || n_cols < 2 || n_rows * n_cols != m.rows) return info;
  bool regular = true;
  const double dlon = lon[1] - lon[0];
  const double dlat = lat[n_cols] - lat[0];
  for (std::size_t r = 0; regular && r < n_rows; ++r) {
    if (r + 1 < n_rows && row_start[r + 1] != (r + 1) * n_cols) regular = false;
    for (std::size_t c = 0; regular && c < n_cols; ++c) {
      const std::size_t i = r * n_cols + c;
      if (!std::isfinite(lat[i]) || !std::isfinite(lon[i]) || std::abs(lon[i] - lon[c]) > 1e-6 * std::abs(dlon) ||
          std::abs(lat[i] - (lat[0] + static_cast<double>(r) * dlat)) > 1e-3 * std::abs(dlat))
        regular = false;
    }
  }
  if (!(std::abs(dlon) > 0.0) || !(std::abs(dlat) > 0.0)) regular = false;
  if (!regular) return info;
  info.regular = true;
  info.n_lat = n_rows;
  info.n_lon = n_cols;
  info.half_dlat = 0.5 * std::abs(dlat);
  info.half_dlon = 0.5 * std::abs(dlon);
  return info;
}

// ---------------------------------------------------------------- KML

// Indices of the rows kept for the KML: finite rows at most one per second,
// the last finite row always, then thinned to `max_points` keeping both ends.
std::vector<std::size_t> decimate(const std::vector<double>& t, const std::vector<double>& lat,
                                  const std::vector<double>& lon, const std::vector<double>& h,
                                  std::size_t max_points) {
  std::vector<std::size_t> keep;
  std::optional<std::size_t> last_valid;
  double t_kept = 0.0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    if (!std::isfinite(t[i]) || !std::isfinite(lat[i]) || !std::isfinite(lon[i]) || !std::isfinite(h[i])) continue;
    last_valid = i;
    if (keep.empty() || t[i] >= t_kept + 1.0 - 1e-6) {
      keep.push_back(i);
      t_kept = t[i];
    }
  }
  if (last_valid && keep.back() != *last_valid) keep.push_back(*last_valid);
  const std::size_t n = keep.size();
  if (n <= max_points) return keep;
  const std::size_t stride = (n - 1 + max_points - 2) / (max_points - 1);  // ceil((n-1)/(max-1))
  std::vector<std::size_t> thin;
  for (std::size_t k = 0; k < n - 1; k += stride) thin.push_back(keep[k]);
  thin.push_back(keep[n - 1]);
  return thin;
}

std::string xmlEscape(const std::string& s) {
  std::string out;
  for (char ch : s) {
    switch (ch) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += ch;
    }
  }
  return out;
}

struct Track {
  std::string name, source, style;
  const Table* table = nullptr;  // columns t_s, lat_deg, lon_deg, h_m
  std::vector<std::size_t> rows;
};

Result<void> writeKml(const std::string& path, const std::string& folder, const std::vector<Track>& tracks) {
  PartialOfstream k;  // renamed when complete (core/partial_file.hpp)
  if (auto r = k.open(path); !r) return r;
  k << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
       "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n"
       "<Document>\n"
       "  <name>magvis report: "
    << xmlEscape(folder)
    << "</name>\n"
       "  <Style id=\"estimate\"><LineStyle><color>ff1c1ae4</color><width>3</width></LineStyle></Style>\n"
       "  <Style id=\"truth\"><LineStyle><color>ff000000</color><width>2</width></LineStyle></Style>\n";
  char buf[96];
  for (const Track& tr : tracks) {
    const Table& t = *tr.table;
    k << "  <Placemark>\n    <name>" << tr.name << "</name>\n    <description>" << xmlEscape(tr.source) << ": "
      << tr.rows.size() << " of " << t.rows << " rows (at most one a second)</description>\n    <styleUrl>#" << tr.style
      << "</styleUrl>\n    <LineString>\n      <altitudeMode>absolute</altitudeMode>\n      <coordinates>\n";
    for (std::size_t i : tr.rows) {
      std::snprintf(buf, sizeof buf, "        %.9f,%.9f,%.3f\n", t[2][i], t[1][i], t[3][i]);
      k << buf;
    }
    k << "      </coordinates>\n    </LineString>\n  </Placemark>\n";
  }
  k << "</Document>\n</kml>\n";
  return k.commit();
}

// ---------------------------------------------------------------- gnuplot

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

std::string col(const Table& t, std::size_t k) { return std::to_string(t.number[k]); }

// "$4" for use inside a gnuplot `using` expression.
std::string dollar(const Table& t, std::size_t k) { return "$" + col(t, k); }

std::string rms(const std::vector<double>& v) {
  double s = 0.0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) {
      s += x * x;
      ++n;
    }
  return n ? num(std::round(std::sqrt(s / static_cast<double>(n)) * 100.0) / 100.0) : "-";
}

// Decimals of degree tick labels for an axis spanning `span` degrees (~8 tics).
int tickDecimals(double span) { return static_cast<int>(std::clamp(std::ceil(-std::log10(span / 8.0)), 0.0, 7.0)); }

void preamble(std::ostringstream& gp, const ReportOptions& o, const std::string& png) {
  gp << "reset\n"
        "set datafile separator ','\n"
        "set terminal pngcairo size "
     << o.width_px << ',' << o.height_px
     << " noenhanced font 'sans,11'\n"
        "set output '"
     << png << "'\n";
}

// One panel of error_ne.png: error, filter ±1σ, CRLB ±1σ where finite.
void errorPanel(std::ostringstream& gp, const Table& e, const char* axis, std::size_t err, std::size_t sigma,
                std::size_t crlb) {
  const std::string f = "'errors.csv' skip 1 using " + col(e, 0) + ":";
  std::vector<std::string> items;
  if (anyFinite(e[sigma]))
    items.push_back(f + "(-" + dollar(e, sigma) + "):(" + dollar(e, sigma) +
                    ") with filledcurves fc rgb '#1f77b4' fs transparent solid 0.25 noborder title '±1σ filter'");
  if (e.has(crlb) && anyFinite(e[crlb])) {
    items.push_back(f + col(e, crlb) + " with lines dt 2 lw 1.5 lc rgb '#d62728' title '±1σ CRLB'");
    items.push_back(f + "(-" + dollar(e, crlb) + ") with lines dt 2 lw 1.5 lc rgb '#d62728' notitle");
  }
  items.push_back(f + col(e, err) + " with lines lw 1.5 lc rgb 'black' title 'error " + axis + "'");
  gp << "set title '" << axis << ": RMS error " << rms(e[err]) << " m'\n";
  gp << "set ylabel '" << axis << " error [m]'\n";
  gp << "plot ";
  for (std::size_t i = 0; i < items.size(); ++i) gp << (i ? ", \\\n     " : "") << items[i];
  gp << '\n';
}

// Runs `exe script` in `dir`; stdout and stderr are captured together.
Result<std::string> runProgram(const std::string& exe, const std::string& dir, const std::string& script) {
  int fds[2];
  if (::pipe(fds) != 0) return Error{std::string("pipe: ") + std::strerror(errno)};
  std::string arg0 = exe, arg1 = "-d", arg2 = script;  // -d: no ~/.gnuplot, the same plots for everyone
  char* argv[] = {arg0.data(), arg1.data(), arg2.data(), nullptr};
  const char* cwd = dir.c_str();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    return Error{std::string("fork: ") + std::strerror(err)};
  }
  if (pid == 0) {  // child: only async-signal-safe calls
    const int null_fd = ::open("/dev/null", O_RDONLY);
    if (null_fd >= 0) ::dup2(null_fd, 0);
    ::dup2(fds[1], 1);
    ::dup2(fds[1], 2);
    ::close(fds[0]);
    ::close(fds[1]);
    if (::chdir(cwd) != 0) ::_exit(126);
    ::execv(argv[0], argv);
    ::_exit(127);
  }
  ::close(fds[1]);
  std::string output;
  char buf[4096];
  for (;;) {
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n > 0)
      output.append(buf, static_cast<std::size_t>(n));
    else if (n == 0 || errno != EINTR)
      break;
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return Error{std::string("waitpid: ") + std::strerror(errno)};
  while (!output.empty() && (output.back() == '\n' || output.back() == ' ')) output.pop_back();
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return output;
  std::string how = WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status))
                                      : "was killed by signal " + std::to_string(WTERMSIG(status));
  if (WIFEXITED(status) && WEXITSTATUS(status) == 126) how += " (cannot enter " + dir + ")";
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) how += " (cannot be executed)";
  return Error{exe + " " + how + " on " + (fs::path(dir) / script).string() +
               (output.empty() ? std::string() : ":\n" + output)};
}

void removeStale(const fs::path& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

}  // namespace

std::string findExecutable(const std::string& name) {
  auto runnable = [](const std::string& p) {
    struct stat st {};
    return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
  };
  if (name.empty()) return {};
  if (name.find('/') != std::string::npos) return runnable(name) ? name : std::string();
  const char* env = std::getenv("PATH");
  const std::string path = env ? env : "/usr/local/bin:/usr/bin:/bin";
  std::size_t start = 0;
  for (;;) {
    const std::size_t colon = path.find(':', start);
    std::string dir = path.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/" + name;
    if (runnable(candidate)) return candidate;
    if (colon == std::string::npos) return {};
    start = colon + 1;
  }
}

Result<ReportFiles> writeReport(const std::string& out_dir, const ReportOptions& o) {
  if (o.width_px < 200 || o.width_px > 10000 || o.height_px < 200 || o.height_px > 10000)
    return Error{"image size " + std::to_string(o.width_px) + "x" + std::to_string(o.height_px) +
                 " px: each side must be 200 .. 10000"};
  if (o.kml_max_points < 2) return Error{"kml_max_points " + std::to_string(o.kml_max_points) + ": at least 2"};
  std::error_code ec;
  if (!fs::exists(out_dir, ec)) return Error{out_dir + ": no such folder (the output folder of magvis run or demo)"};
  if (!fs::is_directory(out_dir, ec)) return Error{out_dir + ": not a folder"};
  const fs::path dir(out_dir);
  auto in = [&](const char* name) { return (dir / name).string(); };
  auto present = [&](const char* name) { return fs::is_regular_file(dir / name, ec); };

  ReportFiles files;
  // Inputs: every file is read and checked before anything is written.
  if (!present("solution.csv"))
    return Error{in("solution.csv") + ": not found (magvis run and magvis demo write it into their output folder)"};
  auto sol = readTable(in("solution.csv"), {{"t_s"}, {"lat_deg"}, {"lon_deg"}, {"h_m"}});
  if (!sol) return sol.error();
  if (sol->rows == 0) return Error{in("solution.csv") + ": no data rows after the header"};

  std::optional<Table> truth, errors, innov, map, vis;
  if (present("truth.csv")) {
    auto t = readTable(in("truth.csv"), {{"t_s"}, {"lat_deg"}, {"lon_deg"}, {"h_m"}});
    if (!t) return t.error();
    truth = std::move(*t);
  }
  if (present("errors.csv")) {
    auto t = readTable(in("errors.csv"), {{"t_s"},
                                          {"err_n_m"},
                                          {"err_e_m"},
                                          {"sigma_n_m"},
                                          {"sigma_e_m"},
                                          {"crlb_sigma_n_m", false},
                                          {"crlb_sigma_e_m", false}});
    if (!t) return t.error();
    errors = std::move(*t);
  }
  if (present("innovations.csv")) {
    auto t = readTable(in("innovations.csv"), {{"t_s"}, {"innovation_nT"}, {"sqrt_s_nT"}, {"accepted"}});
    if (!t) return t.error();
    innov = std::move(*t);
  }
  if (present("vision.csv")) {
    auto t = readTable(in("vision.csv"), {{"t_s"}, {"accepted"}, {"lat_deg"}, {"lon_deg"}});
    if (!t) return t.error();
    vis = std::move(*t);
  }
  if (present("map.csv")) {
    auto t = readTable(in("map.csv"), {{"lat_deg"}, {"lon_deg"}, {"anomaly_nT"}});
    if (!t) return t.error();
    map = std::move(*t);
  }

  // track.kml
  std::vector<Track> tracks;
  {
    Track est{"estimate", in("solution.csv"), "estimate", &*sol, {}};
    est.rows = decimate((*sol)[0], (*sol)[1], (*sol)[2], (*sol)[3], o.kml_max_points);
    if (est.rows.size() < 2)
      return Error{in("solution.csv") + ": fewer than 2 rows with finite t_s, lat_deg, lon_deg and h_m"};
    tracks.push_back(std::move(est));
  }
  if (truth) {
    Track tr{"truth", in("truth.csv"), "truth", &*truth, {}};
    tr.rows = decimate((*truth)[0], (*truth)[1], (*truth)[2], (*truth)[3], o.kml_max_points);
    if (tr.rows.size() >= 2)
      tracks.push_back(std::move(tr));
    else
      files.notes.push_back("track.kml: no truth track: " + in("truth.csv") + " has fewer than 2 finite rows");
  }
  const std::string folder = dir.filename().empty() ? dir.parent_path().filename().string() : dir.filename().string();
  if (auto r = writeKml(in("track.kml"), folder, tracks); !r) return r.error();
  files.written.push_back(in("track.kml"));

  // report.gp
  std::ostringstream gp;
  gp << "# Plots of a magvis run folder, written by `magvis report`. Columns are those\n"
        "# of the CSV headers when it was written. Edit and redraw in this folder:\n"
        "#   gnuplot report.gp\n"
        "set encoding utf8\n";
  std::vector<std::string> pngs;

  // track.png: the map image, the truth, the estimate.
  {
    const Table& s = *sol;
    const bool have_truth = tracks.size() > 1;
    std::optional<MapInfo> mi;
    if (map) {
      MapInfo m = describeMap(*map);
      if (map->rows == 0 || m.masked == map->rows)
        files.notes.push_back("track.png: " + in("map.csv") + " has no finite anomaly_nT: the track alone");
      else
        mi = m;
    }
    Box box;
    for (std::size_t i = 0; i < s.rows; ++i) box.add(s[2][i], s[1][i]);
    if (have_truth)
      for (std::size_t i = 0; i < truth->rows; ++i) box.add((*truth)[2][i], (*truth)[1][i]);
    if (mi) {
      box.add(mi->box.lon0 - mi->half_dlon, mi->box.lat0 - mi->half_dlat);
      box.add(mi->box.lon1 + mi->half_dlon, mi->box.lat1 + mi->half_dlat);
    }
    const double lat_mid = 0.5 * (box.lat0 + box.lat1);
    const double coslat = std::max(0.05, std::cos(lat_mid * kPi / 180.0));
    double dlat = std::max(box.lat1 - box.lat0, 1e-5);
    double dlon = std::max(box.lon1 - box.lon0, 1e-5 / coslat);
    // Widen the narrow side so that the picture at its true aspect ratio fills
    // the plot area (the canvas less the margins and the colour bar).
    const double area = (0.80 * o.height_px) / ((mi ? 0.72 : 0.84) * o.width_px);
    if (dlat / (dlon * coslat) > area)
      dlon = dlat / (area * coslat);
    else
      dlat = area * dlon * coslat;
    const double pad_lat = (mi ? 0.01 : 0.04) * dlat, pad_lon = (mi ? 0.01 : 0.04) * dlon;
    const double lat0 = 0.5 * (box.lat0 + box.lat1) - 0.5 * dlat - pad_lat;
    const double lat1 = 0.5 * (box.lat0 + box.lat1) + 0.5 * dlat + pad_lat;
    const double lon0 = 0.5 * (box.lon0 + box.lon1) - 0.5 * dlon - pad_lon;
    const double lon1 = 0.5 * (box.lon0 + box.lon1) + 0.5 * dlon + pad_lon;
    const double ratio = (lat1 - lat0) / ((lon1 - lon0) * coslat);
    const std::size_t first = tracks.front().rows.front();

    preamble(gp, o, "track.png");
    std::string title = have_truth ? "estimated (solution.csv) and true (truth.csv) track"
                                   : "estimated track (solution.csv)";
    if (mi) title += " over the anomaly map (map.csv)";
    if (mi && mi->masked) title += ", masked cells blank";
    gp << "set title '" << title << "'\n"
       << "set xlabel 'longitude [deg]'\nset ylabel 'latitude [deg]'\n"
       << "set xrange [" << num(lon0) << ":" << num(lon1) << "]\nset yrange [" << num(lat0) << ":" << num(lat1) << "]\n"
       << "set size ratio " << num(ratio) << "\n"
       << "set format x '%." << tickDecimals(lon1 - lon0) << "f'\nset format y '%." << tickDecimals(lat1 - lat0)
       << "f'\nset xtics rotate by -30\n"
       << "set grid front lc rgb '#808080'\n"
       << "set key outside top center horizontal\n"
       << "set label 1 'start' at " << num(s[2][first]) << "," << num(s[1][first])
       << " point pt 7 ps 1.5 lc rgb '#e41a1c' offset 1,1 front\n";
    std::vector<std::string> items;
    if (mi) {
      const double m = mi->abs_max_nT > 0.0 ? mi->abs_max_nT : 1.0;
      gp << "set palette defined (0 '#30123b', 0.15 '#4686fb', 0.35 '#1be5b5', 0.5 '#a4fc3c', 0.65 '#fbb938', "
            "0.85 '#e4460a', 1 '#7a0403')\n"
         << "set cbrange [" << num(-m) << ":" << num(m) << "]\nset cblabel 'anomaly [nT]'\n";
      const Table& mt = *map;
      const std::string u = "'map.csv' skip 1 using " + col(mt, 1) + ":" + col(mt, 0) + ":" + col(mt, 2);
      if (mi->regular) {
        items.push_back(u + " with image notitle");
      } else {
        items.push_back(u + " with points pt 5 ps 0.6 lc palette notitle");
        files.notes.push_back("track.png: " + in("map.csv") +
                              " is not a regular lat-row by lat-row grid: its cells are drawn as points");
      }
    } else {
      gp << "unset colorbox\n";
    }
    if (have_truth)
      items.push_back("'truth.csv' skip 1 using " + col(*truth, 2) + ":" + col(*truth, 1) +
                      " with lines dt 2 lw 2 lc rgb 'black' title 'truth'");
    items.push_back("'solution.csv' skip 1 using " + col(s, 2) + ":" + col(s, 1) +
                    " with lines lw 2 lc rgb '#e41a1c' title 'estimate'");
    if (vis) {
      // Camera frames where the filter was: fixes accepted, and frames
      // rejected after image work (those declined on the prior alone — too
      // high, prior too wide — are left out).
      std::size_t acc = 0, rej = 0;
      for (double v : (*vis)[1]) {
        if (v == 1.0) ++acc;
        if (v == 0.0) ++rej;
      }
      const std::string a = dollar(*vis, 1), u = "'vision.csv' skip 1 using (" + a + " == ";
      items.push_back(u + "1 ? " + dollar(*vis, 3) + " : NaN):" + col(*vis, 2) +
                      " with points pt 7 ps 0.5 lc rgb '#1a9850' title 'vision fix accepted (" + std::to_string(acc) +
                      ")'");
      items.push_back(u + "0 ? " + dollar(*vis, 3) + " : NaN):" + col(*vis, 2) +
                      " with points pt 2 ps 0.6 lc rgb '#7b3294' title 'frame rejected (" + std::to_string(rej) + ")'");
    }
    gp << "plot ";
    for (std::size_t i = 0; i < items.size(); ++i) gp << (i ? ", \\\n     " : "") << items[i];
    gp << '\n';
    pngs.push_back("track.png");
  }

  // error_ne.png
  std::vector<std::string> skipped;
  if (!errors) {
    files.notes.push_back("error_ne.png skipped: no errors.csv in " + out_dir +
                          " (written only when the run has the truth)");
    skipped.push_back("error_ne.png");
  } else if (!anyFinite((*errors)[1]) || !anyFinite((*errors)[2])) {
    files.notes.push_back("error_ne.png skipped: " + in("errors.csv") + " has no finite err_n_m or err_e_m");
    skipped.push_back("error_ne.png");
  } else {
    const Table& e = *errors;
    preamble(gp, o, "error_ne.png");
    gp << "set multiplot layout 2,1 title 'position error, estimate - truth (errors.csv)'\n"
          "set grid\nset key top left opaque box horizontal\nset offsets graph 0, 0, 0.05, 0.05\n"
          "set xlabel 'time [s]'\n";
    errorPanel(gp, e, "north", 1, 3, 5);
    errorPanel(gp, e, "east", 2, 4, 6);
    gp << "unset multiplot\n";
    if (!(e.has(5) && anyFinite(e[5])) && !(e.has(6) && anyFinite(e[6])))
      files.notes.push_back(
          "error_ne.png: no CRLB envelope (" + in("errors.csv") +
          (e.has(5) ? " has no finite crlb_sigma_n_m/crlb_sigma_e_m)" : " has no crlb_sigma columns)"));
    pngs.push_back("error_ne.png");
  }

  // innovations.png
  if (!innov) {
    files.notes.push_back("innovations.png skipped: no innovations.csv in " + out_dir);
    skipped.push_back("innovations.png");
  } else {
    const Table& v = *innov;
    std::size_t accepted = 0, rejected = 0;
    for (std::size_t i = 0; i < v.rows; ++i) {
      if (!std::isfinite(v[1][i]) || !std::isfinite(v[0][i])) continue;
      if (v[3][i] == 1.0) ++accepted;
      if (v[3][i] == 0.0) ++rejected;
    }
    if (accepted + rejected == 0) {
      files.notes.push_back("innovations.png skipped: " + in("innovations.csv") +
                            " has no finite innovation_nT with accepted 0 or 1");
      skipped.push_back("innovations.png");
    } else {
      const std::string a = dollar(v, 3), x = dollar(v, 1), sq = dollar(v, 2);
      std::vector<std::string> items;
      if (anyFinite(v[2]))
        items.push_back("'innovations.csv' skip 1 using " + col(v, 0) + ":(-" + sq + "):(" + sq +
                        ") with filledcurves fc rgb '#1f77b4' fs transparent solid 0.25 noborder title '±√S'");
      if (accepted)
        items.push_back("'innovations.csv' skip 1 using " + col(v, 0) + ":(" + a + " == 1 ? " + x +
                        " : NaN) with points pt 7 ps 0.4 lc rgb '#1f4e79' title 'accepted (" +
                        std::to_string(accepted) + ")'");
      if (rejected)
        items.push_back("'innovations.csv' skip 1 using " + col(v, 0) + ":(" + a + " == 0 ? " + x +
                        " : NaN) with points pt 2 ps 1.0 lw 1.5 lc rgb '#d62728' title 'rejected by the χ² gate (" +
                        std::to_string(rejected) + ")'");
      preamble(gp, o, "innovations.png");
      gp << "set title 'scalar magnetometer innovations (innovations.csv): " << accepted + rejected << " updates, "
         << rejected << " rejected'\n"
         << "set grid\nset key top left opaque box\nset offsets graph 0, 0, 0.05, 0.05\n"
         << "set xlabel 'time [s]'\nset ylabel 'innovation [nT]'\nplot ";
      for (std::size_t i = 0; i < items.size(); ++i) gp << (i ? ", \\\n     " : "") << items[i];
      gp << '\n';
      pngs.push_back("innovations.png");
    }
  }
  gp << "set output\n";

  if (auto r = writeFileAtomically(in("report.gp"), gp.str()); !r) return r.error();
  files.written.push_back(in("report.gp"));

  if (!o.plots) {
    files.notes.push_back("plots not drawn (no gnuplot run): redraw them with `gnuplot report.gp` in " + out_dir);
    return files;
  }
  for (const std::string& p : skipped) removeStale(dir / p);
  const std::string exe = findExecutable(o.gnuplot);
  if (exe.empty())
    return Error{"'" + o.gnuplot + "' not found" + (o.gnuplot.find('/') == std::string::npos ? " on PATH" : "") +
                 ": the plots need gnuplot with the pngcairo terminal; install the Debian package gnuplot-nox "
                 "(scripts/setup.sh installs it). " +
                 in("track.kml") + " and " + in("report.gp") + " were written"};
  for (const std::string& p : pngs) removeStale(dir / p);
  auto out = runProgram(exe, dir.string(), "report.gp");
  if (!out) return out.error();
  std::istringstream lines(*out);
  for (std::string l; std::getline(lines, l);)
    if (!trim(l).empty()) files.notes.push_back("gnuplot: " + l);
  for (const std::string& p : pngs) {
    const fs::path png = dir / p;
    if (!fs::is_regular_file(png, ec) || fs::file_size(png, ec) == 0)
      return Error{exe + " wrote no " + png.string() + " from " + in("report.gp") +
                   (out->empty() ? std::string() : ":\n" + *out)};
    files.written.push_back(png.string());
  }
  return files;
}

}  // namespace magvis::eval
