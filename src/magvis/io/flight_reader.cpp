#include "magvis/io/flight_reader.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>

#include "magvis/core/constants.hpp"
#include "magvis/io/flight_file.hpp"
#include "magvis/io/h5.hpp"

namespace magvis::io {

namespace {

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// One stream of the file: its dataset, read a block of rows at a time.
struct Stream {
  const char* name = "";
  std::optional<H5RowReader> reader;
  std::vector<double> block;
  std::size_t block_first = 0, block_rows = 0;  // the rows held in `block`
  std::size_t next_row = 0;                     // the next row to decode

  std::size_t rows() const { return reader ? reader->rows() : 0; }
  bool done() const { return next_row >= rows(); }
  // The next row's values (at least columns()), reading the block it is in.
  Result<const double*> row(std::size_t chunk) {
    if (next_row >= block_first + block_rows || next_row < block_first) {
      const std::size_t n = std::min(chunk, rows() - next_row);
      if (auto r = reader->read(next_row, n, block); !r) return r.error();
      block_first = next_row;
      block_rows = n;
    }
    return &block[(next_row - block_first) * reader->columns()];
  }
};

// A stream dataset: rows × at least `min_cols` columns.
Result<H5RowReader> openStream(const H5File& f, const std::string& name, std::size_t min_cols) {
  auto r = H5RowReader::open(f, name);
  if (!r) return r.error();
  if (r->rank() != 2 || r->columns() < min_cols)
    return Error{f.path() + ": dataset '" + name + "' is not a magvis-flight stream of at least " +
                 std::to_string(min_cols) + " columns"};
  return r;
}

// A time in seconds as stored, checked and rounded to whole nanoseconds.
Result<Time> toTime(double s, const Stream& st, std::size_t row, const char* column) {
  if (!std::isfinite(s) || std::abs(s) > 1e9)
    return Error{st.reader->where() + " row " + std::to_string(row) + ": " + column + " = " + number(s) +
                 " is not a time (finite seconds within ±1e9 s)"};
  return Time::fromNanoseconds(std::llround(s * 1e9));
}

// Seconds for messages (10 significant digits: 0.01000001, 1e-08).
std::string secondsText(Time t) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", t.seconds());
  return buf;
}

Result<ImuSample> imuRow(const double* r, const Stream& st, std::size_t row) {
  auto t = toTime(r[0], st, row, "t_s");
  if (!t) return t.error();
  auto dt = toTime(r[1], st, row, "dt_s");
  if (!dt) return dt.error();
  if (!(*dt > Time::zero()))
    return Error{st.reader->where() + " row " + std::to_string(row) + ": dt_s = " + number(r[1]) +
                 " s is not an interval (> 0)"};
  return ImuSample{*t, *dt, Vec3(r[2], r[3], r[4]), Vec3(r[5], r[6], r[7])};
}

// An IMU row after the latest one before it: its interval (t - dt, t] may
// start at most half an interval before that row's end (recorder jitter);
// more is two rows claiming the same time (a row 10 ns after the one before
// with dt 2.5 ms). Rows at or before it (duplicates, reversals) are the
// engine's to count.
Result<void> checkImuStep(const ImuSample& m, std::size_t row, const ImuSample& prev, std::size_t prev_row,
                          const Stream& st) {
  if (!(m.t > prev.t) || 2 * (m.t - prev.t).nanoseconds() >= m.dt.nanoseconds()) return {};
  return Error{st.reader->where() + " row " + std::to_string(row) + ": t_s = " + secondsText(m.t) + " s is " +
               secondsText(m.t - prev.t) + " s after row " + std::to_string(prev_row) +
               " (t_s = " + secondsText(prev.t) + " s) but dt_s = " + secondsText(m.dt) +
               " s: the intervals overlap (an IMU row's interval t_s - dt_s .. t_s may start at most half an interval "
               "before the end of the row before it)"};
}

Result<TruthSample> truthRow(const double* r, std::size_t cols, const Stream& st, std::size_t row) {
  auto t = toTime(r[0], st, row, "t_s");
  if (!t) return t.error();
  TruthSample x;
  x.t = *t;
  x.lat_rad = r[1];
  x.lon_rad = r[2];
  x.h_m = r[3];
  x.v_eb_n = Vec3(r[4], r[5], r[6]);
  x.q_n_b = Quat(r[7], r[8], r[9], r[10]);
  if (cols >= 21) {
    x.f_ib_b = Vec3(r[15], r[16], r[17]);
    x.w_ib_b = Vec3(r[18], r[19], r[20]);
  }
  return x;
}

Result<mag::Map> flightMap(const H5File& file, const std::string& path) {
  const H5File* f = &file;
  auto m = f->read("/map/map");
  auto xx = f->read("/map/xx");
  auto yy = f->read("/map/yy");
  auto alt = f->readScalar("/map/alt");
  if (!m || !xx || !yy || !alt) return Error{path + ": /map is incomplete (map, xx, yy, alt)"};
  mag::MapGrid g;
  g.ny = static_cast<int>(yy->size());
  g.nx = static_cast<int>(xx->size());
  if (g.ny < 2 || g.nx < 2 || m->size() != static_cast<std::size_t>(g.ny) * static_cast<std::size_t>(g.nx))
    return Error{path + ": /map/map does not match /map/xx and /map/yy"};
  g.lat0_rad = yy->data[0] * constants::kDegToRad;
  g.lon0_rad = xx->data[0] * constants::kDegToRad;
  g.dlat_rad = (yy->data[1] - yy->data[0]) * constants::kDegToRad;
  g.dlon_rad = (xx->data[1] - xx->data[0]) * constants::kDegToRad;
  g.alt_m = *alt;
  g.values_nT = m->data;
  if (f->has("/map/mask")) {
    auto mask = f->read("/map/mask");
    if (!mask) return mask.error();
    g.mask.reserve(mask->data.size());
    for (std::size_t k = 0; k < mask->data.size(); ++k) {
      const double v = mask->data[k];
      if (v != 0.0 && v != 1.0)
        return Error{path + ": dataset '/map/mask' value " + std::to_string(k) + " is " + number(v) +
                     " (1 valid, 0 masked)"};
      g.mask.push_back(v == 1.0 ? 1 : 0);
    }
  }
  return mag::Map::create(std::move(g), path + " /map");
}

}  // namespace

// The six streams in the order of their kinds' ranks (sample/sample.hpp).
struct FlightReader::Impl {
  enum Kind { kImu, kTruth, kBaro, kScalar, kVector, kFix, kKinds };
  H5File file;
  std::size_t chunk = 4096;
  std::array<Stream, kKinds> streams;
  Stream has_height;  // one row per /position_fix row (absent: every fix is 3-D)
  std::array<std::optional<FlightItem>, kKinds> head;
  std::array<SampleKey, kKinds> key{};
  std::optional<Error> failed;          // a row that could not be read: returned after the items before it
  std::optional<ImuSample> latest_imu;  // the latest IMU row so far (checkImuStep), and its row
  std::size_t latest_imu_row = 0;

  explicit Impl(H5File f) : file(std::move(f)) {}

  // Decodes stream k's next row into head[k] (none at its end).
  Result<void> fill(int k) {
    Stream& s = streams[static_cast<std::size_t>(k)];
    auto& h = head[static_cast<std::size_t>(k)];
    h.reset();
    if (s.done()) return {};
    const std::size_t row = s.next_row;
    auto r = s.row(chunk);
    if (!r) return r.error();
    const double* v = *r;
    switch (k) {
      case kImu: {
        auto m = imuRow(v, s, row);
        if (!m) return m.error();
        if (latest_imu) {
          if (auto c = checkImuStep(*m, row, *latest_imu, latest_imu_row, s); !c) return c.error();
        }
        if (!latest_imu || m->t > latest_imu->t) {
          latest_imu = *m;
          latest_imu_row = row;
        }
        h = FlightItem(Sample(*m));
        break;
      }
      case kTruth: {
        auto x = truthRow(v, s.reader->columns(), s, row);
        if (!x) return x.error();
        h = FlightItem(*x);
        break;
      }
      case kBaro: {
        auto t = toTime(v[0], s, row, "t_s");
        if (!t) return t.error();
        h = FlightItem(Sample(BaroSample{*t, v[1]}));
        break;
      }
      case kScalar: {
        auto t = toTime(v[0], s, row, "t_s");
        if (!t) return t.error();
        h = FlightItem(Sample(ScalarMagSample{*t, v[1], 1}));
        break;
      }
      case kVector: {
        auto t = toTime(v[0], s, row, "t_s");
        if (!t) return t.error();
        h = FlightItem(Sample(VectorMagSample{*t, Vec3(v[1], v[2], v[3]), 1}));
        break;
      }
      default: {
        PositionFix p;
        auto t = toTime(v[0], s, row, "t_s");
        if (!t) return t.error();
        auto a = toTime(v[1], s, row, "available_s");
        if (!a) return a.error();
        p.t = *t;
        p.available = *a;
        p.lat_rad = v[2];
        p.lon_rad = v[3];
        p.h_m = v[4];
        p.cov_ned_m2 = Vec3(v[5], v[6], v[7]).asDiagonal();
        if (has_height.reader) {
          has_height.next_row = row;
          auto hh = has_height.row(chunk);
          if (!hh) return hh.error();
          auto b = hasHeightValue(has_height.reader->where(), row, **hh);
          if (!b) return b.error();
          p.has_height = *b;
        }
        h = FlightItem(Sample(p));
        break;
      }
    }
    key[static_cast<std::size_t>(k)] = keyOf(*h);
    ++s.next_row;
    return {};
  }
};

FlightReader::FlightReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
FlightReader::~FlightReader() = default;

Result<std::unique_ptr<FlightReader>> FlightReader::open(const std::string& path, std::size_t chunk_rows) {
  auto f = H5File::open(path);
  if (!f) return f.error();
  auto fmt = f->readStringAttribute("/", "format");
  if (!fmt || *fmt != kFlightFormat)
    return Error{path + ": not a magvis-flight file (root attribute 'format' is " +
                 (fmt ? "'" + *fmt + "'" : std::string("absent")) + ")"};
  auto impl = std::make_unique<Impl>(std::move(*f));
  impl->chunk = std::max<std::size_t>(chunk_rows, 1);
  FlightHeader h;
  h.path = path;
  auto yaml = impl->file.readString("/scenario");
  if (!yaml) return yaml.error();
  h.scenario_yaml = std::move(*yaml);

  struct Spec {
    const char* name;
    std::size_t min_cols;
    bool required;
  };
  const Spec specs[Impl::kKinds] = {{"/imu", 8, true},        {"/truth", 11, false},    {"/baro", 2, true},
                                    {"/scalar_mag", 2, true}, {"/vector_mag", 4, true}, {"/position_fix", 8, true}};
  for (int k = 0; k < Impl::kKinds; ++k) {
    const Spec& sp = specs[k];
    Stream& s = impl->streams[static_cast<std::size_t>(k)];
    s.name = sp.name;
    if (!sp.required && !impl->file.has(sp.name)) continue;
    auto r = openStream(impl->file, sp.name, sp.min_cols);
    if (!r) return r.error();
    s.reader.emplace(std::move(*r));
  }
  if (impl->file.has(kFixHasHeight)) {
    auto r = H5RowReader::open(impl->file, kFixHasHeight);
    if (!r) return r.error();
    const std::string where = path + ": dataset '" + kFixHasHeight + "'";
    if (r->columns() != 1)
      return Error{where + " has " + std::to_string(r->columns()) +
                   " columns; it must be one column, one row per position fix"};
    if (r->rows() != impl->streams[Impl::kFix].rows())
      return Error{where + " has " + std::to_string(r->rows()) + " rows, /position_fix has " +
                   std::to_string(impl->streams[Impl::kFix].rows())};
    impl->has_height.reader.emplace(std::move(*r));
  }
  h.imu_rows = impl->streams[Impl::kImu].rows();
  h.truth_rows = impl->streams[Impl::kTruth].rows();
  h.baro_rows = impl->streams[Impl::kBaro].rows();
  h.scalar_rows = impl->streams[Impl::kScalar].rows();
  h.vector_rows = impl->streams[Impl::kVector].rows();
  h.fix_rows = impl->streams[Impl::kFix].rows();

  // The first and last rows of the IMU and the truth, and the highest truth
  // height (read through in blocks).
  std::vector<double> row;
  Stream& imu = impl->streams[Impl::kImu];
  for (std::size_t i : {std::size_t{0}, h.imu_rows - 1}) {
    if (h.imu_rows == 0) break;
    if (auto r = imu.reader->read(i, 1, row); !r) return r.error();
    auto m = imuRow(row.data(), imu, i);
    if (!m) return m.error();
    (i == 0 ? h.first_imu : h.last_imu) = *m;
  }
  Stream& truth = impl->streams[Impl::kTruth];
  if (h.truth_rows > 0) {
    const std::size_t c = truth.reader->columns();
    h.max_truth_h_m = -std::numeric_limits<double>::infinity();
    for (std::size_t first = 0; first < h.truth_rows; first += impl->chunk) {
      const std::size_t n = std::min(impl->chunk, h.truth_rows - first);
      if (auto r = truth.reader->read(first, n, row); !r) return r.error();
      for (std::size_t i = 0; i < n; ++i) h.max_truth_h_m = std::max(h.max_truth_h_m, row[i * c + 3]);
      if (first == 0) {
        auto x = truthRow(row.data(), c, truth, 0);
        if (!x) return x.error();
        h.first_truth = *x;
      }
      if (first + n == h.truth_rows) {
        auto x = truthRow(&row[(n - 1) * c], c, truth, h.truth_rows - 1);
        if (!x) return x.error();
        h.last_truth = *x;
      }
    }
  }
  if (impl->file.has("/map/map")) {
    auto map = flightMap(impl->file, path);
    if (!map) return map.error();
    h.map = std::move(*map);
  }
  for (int k = 0; k < Impl::kKinds; ++k)
    if (auto r = impl->fill(k); !r) return r.error();
  std::unique_ptr<FlightReader> out(new FlightReader(std::move(impl)));
  out->header_ = std::move(h);
  return out;
}

Result<std::optional<FlightItem>> FlightReader::next() {
  Impl& m = *impl_;
  if (m.failed) {
    Error e = std::move(*m.failed);
    m.failed.reset();
    m.head = {};
    return e;
  }
  int best = -1;
  for (int k = 0; k < Impl::kKinds; ++k) {
    const auto i = static_cast<std::size_t>(k);
    if (m.head[i] && (best < 0 || m.key[i] < m.key[static_cast<std::size_t>(best)])) best = k;
  }
  if (best < 0) return std::optional<FlightItem>{};
  std::optional<FlightItem> out = std::move(m.head[static_cast<std::size_t>(best)]);
  if (auto r = m.fill(best); !r) m.failed = r.error();
  return out;
}

Result<FlightHeader> readFlightHeader(const std::string& path) {
  auto r = FlightReader::open(path, 4096);
  if (!r) return r.error();
  return (*r)->header();
}

Result<mag::Map> readFlightMap(const std::string& path) {
  auto f = H5File::open(path);
  if (!f) return f.error();
  if (!f->has("/map/map")) return Error{path + ": no /map group (not a magvis-flight file with a map)"};
  return flightMap(*f, path);
}

}  // namespace magvis::io
