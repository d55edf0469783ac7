#include "magvis/io/xyz_convert.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <optional>

#include "magvis/core/partial_file.hpp"
#include "magvis/io/h5.hpp"

namespace magvis::io {

namespace {

std::string upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}
std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// SGL's column names and MagNav.jl's field names for them.
const std::map<std::string, std::string>& fieldNames() {
  static const std::map<std::string, std::string> m = [] {
    std::map<std::string, std::string> t{{"LINE", "line"},
                                         {"FLIGHT", "flight"},
                                         {"FLT", "flight"},
                                         {"TIME", "tt"},
                                         {"UTM-X", "utm_x"},
                                         {"UTM-Y", "utm_y"},
                                         {"UTM-Z", "utm_z"},
                                         {"MSL-Z", "msl"},
                                         {"LAT", "lat"},
                                         {"LONG", "lon"},
                                         {"BARO", "baro"},
                                         {"RADAR", "radar"},
                                         {"TOPO", "topo"},
                                         {"DEM", "dem"},
                                         {"DRAPE", "drape"},
                                         {"PITCH", "pitch"},
                                         {"ROLL", "roll"},
                                         {"AZIMUTH", "yaw"},
                                         {"DIURNAL", "diurnal"},
                                         {"COMPMAG1", "mag_1_c"},
                                         {"LAGMAG1", "mag_1_lag"},
                                         {"DCMAG1", "mag_1_dc"},
                                         {"IGRFMAG1", "mag_1_igrf"},
                                         {"OGS_MAG", "ogs_mag"},
                                         {"OGS_HGT", "ogs_alt"},
                                         {"INS_WANDER", "ins_wander"},
                                         {"INS_LAT", "ins_lat"},
                                         {"INS_LON", "ins_lon"},
                                         {"INS_HGT", "ins_alt"},
                                         {"INS_VEL_N", "ins_vn"},
                                         {"INS_VEL_W", "ins_vw"},
                                         {"INS_VEL_V", "ins_vu"},
                                         {"PITCHRT", "pitch_rt"},
                                         {"ROLLRT", "roll_rt"},
                                         {"YAWRT", "yaw_rt"},
                                         {"LONG_ACC", "lon_acc"},
                                         {"LAT_ACC", "lat_acc"},
                                         {"NORM_ACC", "alt_acc"},
                                         {"TRUE_AS", "tas"},
                                         {"PITOT_P", "pitot_p"},
                                         {"STATIC_P", "static_p"},
                                         {"TOT_P", "total_p"},
                                         {"CUR_COM1", "cur_com_1"},
                                         {"CUR_ACHI", "cur_ac_hi"},
                                         {"CUR_ACLO", "cur_ac_lo"},
                                         {"CUR_TANK", "cur_tank"},
                                         {"CUR_FLAP", "cur_flap"},
                                         {"CUR_STRB", "cur_strb"},
                                         {"CUR_SRVO_O", "cur_srvo_o"},
                                         {"CUR_SRVO_M", "cur_srvo_m"},
                                         {"CUR_SRVO_I", "cur_srvo_i"},
                                         {"CUR_IHTR", "cur_heat"},
                                         {"CUR_ACPWR", "cur_acpwr"},
                                         {"CUR_OUTPWR", "cur_outpwr"},
                                         {"CUR_BAT1", "cur_bat_1"},
                                         {"CUR_BAT2", "cur_bat_2"},
                                         {"V_ACPWR", "vol_acpwr"},
                                         {"V_OUTPWR", "vol_outpwr"},
                                         {"V_BAT1", "vol_bat_1"},
                                         {"V_BAT2", "vol_bat_2"},
                                         {"V_RESP", "vol_res_p"},
                                         {"V_RESN", "vol_res_n"},
                                         {"V_BACKP", "vol_back_p"},
                                         {"V_BACKN", "vol_back_n"},
                                         {"V_GYRO1", "vol_gyro_1"},
                                         {"V_GYRO2", "vol_gyro_2"},
                                         {"V_ACCP", "vol_acc_p"},
                                         {"V_ACCN", "vol_acc_n"},
                                         {"V_BLOCK", "vol_block"},
                                         {"V_BACK", "vol_back"},
                                         {"V_SERVO", "vol_srvo"},
                                         {"V_CABT", "vol_cabt"},
                                         {"V_FAN", "vol_fan"}};
    for (int k = 1; k <= 5; ++k) t["UNCOMPMAG" + std::to_string(k)] = "mag_" + std::to_string(k) + "_uc";
    for (const char* f : {"A", "B", "C", "D"}) {
      const std::string lf = lower(f);
      for (const char* a : {"X", "Y", "Z"}) t[std::string("FLUX") + f + "_" + a] = "flux_" + lf + "_" + lower(a);
      t[std::string("FLUX") + f + "_TOT"] = "flux_" + lf + "_t";
    }
    for (const char* a : {"X", "Y", "Z"}) t[std::string("INS_ACC_") + a] = std::string("ins_acc_") + lower(a);
    return t;
  }();
  return m;
}

inline bool space(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; }

// The whitespace-separated tokens of [b, e).
void tokens(const char* b, const char* e, std::vector<std::pair<const char*, const char*>>& out) {
  out.clear();
  while (b < e) {
    while (b < e && space(*b)) ++b;
    if (b == e) break;
    const char* s = b;
    while (b < e && !space(*b)) ++b;
    out.emplace_back(s, b);
  }
}

std::optional<double> number(const char* b, const char* e) {
  if (b < e && *b == '+') ++b;  // from_chars takes no leading '+'
  double v = 0.0;
  const auto r = std::from_chars(b, e, v);
  if (r.ec != std::errc() || r.ptr != e) return std::nullopt;
  return v;
}

// Reads a file a block at a time and hands out its lines (without the '\n').
class LineReader {
 public:
  explicit LineReader(std::FILE* f) : f_(f), buf_(std::size_t{8} << 20) {}
  bool next(const char*& b, const char*& e) {
    for (;;) {
      const char* nl = static_cast<const char*>(std::memchr(buf_.data() + pos_, '\n', end_ - pos_));
      if (nl) {
        b = buf_.data() + pos_;
        e = nl;
        pos_ = static_cast<std::size_t>(nl - buf_.data()) + 1;
        return true;
      }
      if (eof_) {
        if (pos_ == end_) return false;
        b = buf_.data() + pos_;
        e = buf_.data() + end_;
        pos_ = end_;
        return true;
      }
      // Keep the partial line, refill behind it.
      std::memmove(buf_.data(), buf_.data() + pos_, end_ - pos_);
      end_ -= pos_;
      pos_ = 0;
      if (end_ == buf_.size()) buf_.resize(buf_.size() * 2);  // a line longer than the buffer
      const std::size_t n = std::fread(buf_.data() + end_, 1, buf_.size() - end_, f_);
      bytes_ += n;
      end_ += n;
      if (n == 0) eof_ = true;
    }
  }
  std::uint64_t bytes() const { return bytes_; }
  bool failed() const { return std::ferror(f_) != 0; }

 private:
  std::FILE* f_;
  std::vector<char> buf_;
  std::size_t pos_ = 0, end_ = 0;
  std::uint64_t bytes_ = 0;
  bool eof_ = false;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

}  // namespace

std::string xyzFieldName(const std::string& xyz_name) {
  const auto it = fieldNames().find(upper(xyz_name));
  return it != fieldNames().end() ? it->second : lower(xyz_name);
}

Result<XyzSummary> convertXyz(const std::string& in, const std::string& out, const XyzOptions& o) {
  std::unique_ptr<std::FILE, FileCloser> f(std::fopen(in.c_str(), "rb"));
  if (!f) return Error{in + ": cannot be opened"};
  std::vector<double> wanted;
  for (const std::string& l : o.lines) {
    auto v = number(l.data(), l.data() + l.size());
    if (!v) return Error{"--lines: '" + l + "' is not a line number"};
    wanted.push_back(*v);
  }
  PartialFile partial(out);  // removed on failure
  XyzSummary sum;
  std::optional<H5File> h5;
  std::vector<H5RowWriter> writers;
  std::string last_comment;
  std::vector<std::pair<const char*, const char*>> tok;
  std::size_t ncols = 0;
  int line_col = -1;           // the LINE column, if any
  bool line_appended = false;  // the `line` column made from Line headers
  std::optional<double> current_line;
  std::vector<double> row;
  // A failure removes the partial output (the writers close first).
  const auto fail = [&](std::string msg) -> Result<XyzSummary> {
    writers.clear();
    h5.reset();
    return Error{std::move(msg)};
  };
  const auto where = [&](std::uint64_t n) { return in + ": line " + std::to_string(n); };

  LineReader reader(f.get());
  const char* b = nullptr;
  const char* e = nullptr;
  std::uint64_t n = 0;
  bool stopped = false;
  while (reader.next(b, e)) {
    ++n;
    if (o.stop && n % 4096 == 0 && o.stop()) {
      stopped = true;
      break;
    }
    while (b < e && space(*b)) ++b;
    while (e > b && space(e[-1])) --e;
    if (b == e) continue;
    if (*b == '/') {
      if (!h5) last_comment.assign(b + 1, e);
      continue;
    }
    if (std::isalpha(static_cast<unsigned char>(*b))) {
      tokens(b, e, tok);
      const std::string kw = upper(std::string(tok[0].first, tok[0].second));
      if ((kw == "LINE" || kw == "TIE") && tok.size() == 2) {
        const auto v = number(tok[1].first, tok[1].second);
        if (!v) return fail(where(n) + ": '" + std::string(b, e) + "' has no line number");
        current_line = *v;
        continue;
      }
      return fail(where(n) + ": '" + std::string(b, std::min(e, b + 60)) +
                  "' is neither a comment (/), a line header (Line N) nor data");
    }
    // A data line. The first one fixes the columns from the last comment.
    if (!h5) {
      tokens(last_comment.data(), last_comment.data() + last_comment.size(), tok);
      if (tok.empty())
        return fail(where(n) + ": data before any column names (the last comment line before the data names them)");
      auto file = H5File::open(partial.partialPath(), H5File::Mode::kTruncate);
      if (!file) return fail(file.error().message);
      h5.emplace(std::move(*file));
      std::vector<std::string> names;
      for (const auto& [tb, te] : tok) {
        const std::string x(tb, te), name = xyzFieldName(x);
        // A column becomes an HDF5 dataset of that name: '/' would make it a
        // group path, "." a name HDF5 reserves.
        if (name.find('/') != std::string::npos || name == "." || name == "..")
          return fail(where(n) + ": the column names before it include '" + x +
                      "', which cannot name a dataset (no '/', not '.' or '..'): rename it in that comment line");
        if (std::find(names.begin(), names.end(), name) != names.end())
          return fail(in + ": columns '" + x + "' and an earlier one both become '" + name + "'");
        if (upper(x) == "LINE") line_col = static_cast<int>(names.size());
        names.push_back(name);
        sum.columns.emplace_back(x, name);
      }
      ncols = names.size();
      if (line_col < 0) {
        names.emplace_back("line");
        sum.columns.emplace_back("(Line headers)", "line");
        line_appended = true;
      }
      for (const std::string& name : names) {
        auto w = H5RowWriter::createColumn(*h5, "/" + name, o.chunk_rows);
        if (!w) return fail(w.error().message);
        writers.push_back(std::move(*w));
      }
      row.resize(names.size());
    }
    tokens(b, e, tok);
    if (tok.size() != ncols)
      return fail(where(n) + " has " + std::to_string(tok.size()) + " values, the column names " +
                  std::to_string(ncols));
    for (std::size_t k = 0; k < ncols; ++k) {
      const auto [tb, te] = tok[k];
      if (te - tb == 1 && *tb == '*') {
        row[k] = std::nan("");
        ++sum.dummies;
        continue;
      }
      const auto v = number(tb, te);
      if (!v)
        return fail(where(n) + ", column '" + sum.columns[k].first + "': '" + std::string(tb, te) +
                    "' is not a number");
      row[k] = *v;
    }
    if (line_appended) row[ncols] = current_line ? *current_line : std::nan("");
    const double line = line_col >= 0 ? row[static_cast<std::size_t>(line_col)] : row[ncols];
    if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), line) == wanted.end()) {
      ++sum.rows_skipped;
      continue;
    }
    {
      char s[32] = "none";
      if (!std::isnan(line)) std::snprintf(s, sizeof s, "%.10g", line);
      if (sum.lines.empty() || sum.lines.back() != s) sum.lines.emplace_back(s);
    }
    for (std::size_t k = 0; k < row.size(); ++k)
      if (auto r = writers[k].append(&row[k]); !r) return fail(r.error().message);
    ++sum.rows;
  }
  if (!stopped && reader.failed()) return fail(in + ": read failed after " + std::to_string(reader.bytes()) + " bytes");
  if (!stopped && o.stop && o.stop()) stopped = true;
  if (!h5 && stopped) return fail(in + ": stopped before the first data line: nothing written");
  if (!h5) return fail(in + ": no data lines");
  for (H5RowWriter& w : writers)
    if (auto r = w.flush(); !r) return fail(r.error().message);
  if (auto r = h5->writeStringAttribute("/", "source", in); !r) return fail(r.error().message);
  if (stopped) {
    if (auto r = h5->writeScalarAttribute("/", "complete", 0.0); !r) return fail(r.error().message);
    if (auto r = h5->writeStringAttribute("/", "interrupted", "stopped after input line " + std::to_string(n)); !r)
      return fail(r.error().message);
  }
  writers.clear();
  h5.reset();
  sum.bytes = reader.bytes();
  if (stopped) {
    partial.keep();
    sum.complete = false;
    sum.written = partial.partialPath();
    return sum;
  }
  if (auto r = partial.commit(); !r) return fail(r.error().message);
  sum.written = out;
  return sum;
}

}  // namespace magvis::io
