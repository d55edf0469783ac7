#include "magvis/session/flight_writers.hpp"

#include <cmath>

#include "magvis/config/scenario_file.hpp"
#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"

namespace magvis::session {

using io::FlatColumns;
using io::H5Array;
using io::H5File;
using io::H5RowWriter;
namespace c = magvis::constants;

namespace {

Result<std::unique_ptr<H5RowWriter>> stream(H5File& f, const std::string& name, const std::vector<std::string>& cols) {
  auto w = H5RowWriter::create(f, name, cols.size(), cols);
  if (!w) return w.error();
  return std::make_unique<H5RowWriter>(std::move(*w));
}

H5Array array1(const std::vector<double>& v) { return H5Array{{v.size()}, v}; }

Result<void> writeTerrain(H5File& f, const sim::TerrainMap& t) {
  const std::vector<std::size_t> dims{static_cast<std::size_t>(t.rows()), static_cast<std::size_t>(t.cols())};
  if (auto r = f.write("/terrain/classes", H5Array{dims, std::vector<double>(t.classes().begin(), t.classes().end())});
      !r)
    return r;
  if (auto r = f.write("/terrain/clouds", H5Array{dims, std::vector<double>(t.clouds().begin(), t.clouds().end())}); !r)
    return r;
  if (auto r = f.writeScalarAttribute("/terrain", "north0_m", t.north0_m()); !r) return r;
  if (auto r = f.writeScalarAttribute("/terrain", "east0_m", t.east0_m()); !r) return r;
  if (auto r = f.writeScalarAttribute("/terrain", "cell_m", t.cell_m()); !r) return r;
  return f.writeStringAttribute("/terrain", "classes", "0 field, 1 forest, 2 water, 3 town; clouds 1 = cloud");
}

}  // namespace

Result<std::unique_ptr<FlightFileWriter>> FlightFileWriter::create(const std::string& path, const sim::Scenario& s,
                                                                   const sim::SimulationWorld& w, const mag::Map& map) {
  PartialFile partial(path);
  auto f = H5File::open(partial.partialPath(), H5File::Mode::kTruncate);
  if (!f) return f.error();
  std::unique_ptr<FlightFileWriter> out(new FlightFileWriter(std::move(partial), std::move(*f)));
  H5File& h = *out->file_;
  if (auto r = h.writeStringAttribute("/", "format", io::kFlightFormat); !r) return r.error();
  if (auto r = h.writeScalarAttribute("/", "version", io::kFlightVersion); !r) return r.error();
  if (auto r = h.writeString("/scenario", config::scenarioToYaml(s)); !r) return r.error();
  if (auto r = io::writeFlightMap(h, map, w.map_source); !r) return r.error();
  if (auto r = writeTerrain(h, *w.terrain); !r) return r.error();
  const VecX& a = w.tl_coefficients;
  if (auto r = h.write("/tolles_lawson_true", array1(std::vector<double>(a.data(), a.data() + a.size()))); !r)
    return r.error();
  struct Spec {
    std::unique_ptr<H5RowWriter>* w;
    const char* name;
    std::vector<std::string> cols;
  };
  const Spec specs[] = {
      {&out->imu_, "/imu", {"t_s", "dt_s", "dtheta_x", "dtheta_y", "dtheta_z", "dv_x", "dv_y", "dv_z"}},
      {&out->truth_, "/truth", {"t_s",    "lat_rad", "lon_rad", "h_m",         "vn",          "ve",
                                "vd",     "qw",      "qx",      "qy",          "qz",          "roll",
                                "pitch",  "yaw",     "leg",     "f_x",         "f_y",         "f_z",
                                "w_x",    "w_y",     "w_z",     "ins_lat_rad", "ins_lon_rad", "ins_h_m",
                                "ins_vn", "ins_ve",  "ins_vd",  "ins_roll",    "ins_pitch",   "ins_yaw"}},
      {&out->scalar_,
       "/scalar_mag",
       {"t_s", "value_nT", "main_nT", "anomaly_nT", "temporal_nT", "diurnal_nT", "aircraft_nT", "noise_nT"}},
      {&out->vector_,
       "/vector_mag",
       {"t_s", "x_nT", "y_nT", "z_nT", "earth_x_nT", "earth_y_nT", "earth_z_nT", "aircraft_x_nT", "aircraft_y_nT",
        "aircraft_z_nT"}},
      {&out->baro_, "/baro", {"t_s", "alt_m", "true_alt_m", "bias_m"}},
      {&out->fix_,
       "/position_fix",
       {"t_s", "available_s", "lat_rad", "lon_rad", "h_m", "var_n_m2", "var_e_m2", "var_d_m2"}},
      // Its own dataset, not a ninth column, so that readers of /position_fix
      // that take a fixed column count read new files as before.
      {&out->fix_has_height_, io::kFixHasHeight, {"has_height"}},
      {&out->outage_, "/position_fix_outage", {"t_s", "reason"}},
  };
  for (const Spec& sp : specs) {
    auto w2 = stream(h, sp.name, sp.cols);
    if (!w2) return w2.error();
    *sp.w = std::move(*w2);
  }
  if (auto r = h.writeStringAttribute("/position_fix_outage", "reasons", "0 water, 1 forest, 2 cloud"); !r)
    return r.error();
  if (s.base_station.enabled) {
    auto b = stream(h, io::kBaseStation, {"t_s", "value_nT", "variation_nT"});
    if (!b) return b.error();
    out->base_ = std::move(*b);
  }
  return out;
}

void FlightFileWriter::put(H5RowWriter& w, std::initializer_list<double> row) {
  if (!status_ || !file_) return;
  if (auto r = w.append(row.begin()); !r) status_ = r;
}

Result<void> FlightFileWriter::finish(const std::string& interrupted) {
  if (!file_) return Error{partial_.path() + ": finished twice"};
  for (auto* w : {&imu_, &truth_, &scalar_, &vector_, &baro_, &fix_, &fix_has_height_, &outage_, &base_})
    if (*w && status_)
      if (auto r = (*w)->flush(); !r) status_ = r;
  if (status_ && !interrupted.empty()) {
    if (auto r = file_->writeScalarAttribute("/", "complete", 0.0); !r) status_ = r;
    if (auto r = file_->writeStringAttribute("/", "interrupted", interrupted); !r && status_) status_ = r;
  }
  for (auto* w : {&imu_, &truth_, &scalar_, &vector_, &baro_, &fix_, &fix_has_height_, &outage_, &base_}) w->reset();
  file_.reset();  // the last object of the file: closes it
  if (!status_) return status_;
  if (!interrupted.empty()) {
    partial_.keep();
    written_ = partial_.partialPath();
    return {};
  }
  if (auto r = partial_.commit(); !r) return r;
  written_ = partial_.path();
  return {};
}

void FlightFileWriter::imu(const ImuSample& m) {
  put(*imu_, {m.t.seconds(), m.dt.seconds(), m.dtheta_b.x(), m.dtheta_b.y(), m.dtheta_b.z(), m.dv_b.x(), m.dv_b.y(),
              m.dv_b.z()});
}

void FlightFileWriter::truth(const TruthSample& t, const Vec3& e, const ins::NavState& i, std::size_t leg) {
  const Vec3 ie = geo::dcmToEuler(i.C_n_b());
  put(*truth_, {t.t.seconds(), t.lat_rad,     t.lon_rad,     t.h_m,        t.v_eb_n.x(),
                t.v_eb_n.y(),  t.v_eb_n.z(),  t.q_n_b.w(),   t.q_n_b.x(),  t.q_n_b.y(),
                t.q_n_b.z(),   e.x(),         e.y(),         e.z(),        static_cast<double>(leg),
                t.f_ib_b.x(),  t.f_ib_b.y(),  t.f_ib_b.z(),  t.w_ib_b.x(), t.w_ib_b.y(),
                t.w_ib_b.z(),  i.lla.lat_rad, i.lla.lon_rad, i.lla.h_m,    i.v_eb_n.x(),
                i.v_eb_n.y(),  i.v_eb_n.z(),  ie.x(),        ie.y(),       ie.z()});
}

void FlightFileWriter::baseStation(const sim::BaseStationSample& b) {
  if (base_) put(*base_, {b.t.seconds(), b.value_nT, b.variation_nT});
}

void FlightFileWriter::scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& m) {
  put(*scalar_,
      {s.t.seconds(), s.value_nT, m.main_nT, m.anomaly_nT, m.temporal_nT, m.diurnal_nT, m.aircraft_nT, m.noise_nT});
}

void FlightFileWriter::vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) {
  put(*vector_, {s.t.seconds(), s.B_b_nT.x(), s.B_b_nT.y(), s.B_b_nT.z(), e.x(), e.y(), e.z(), a.x(), a.y(), a.z()});
}

void FlightFileWriter::baro(const BaroSample& s, double true_alt_m, double bias_m) {
  put(*baro_, {s.t.seconds(), s.alt_m, true_alt_m, bias_m});
}

void FlightFileWriter::fix(const PositionFix& f) {
  put(*fix_, {f.t.seconds(), f.available.seconds(), f.lat_rad, f.lon_rad, f.h_m, f.cov_ned_m2(0, 0), f.cov_ned_m2(1, 1),
              f.cov_ned_m2(2, 2)});
  put(*fix_has_height_, {f.has_height ? 1.0 : 0.0});
}

void FlightFileWriter::fixOutage(Time t, sim::FixOutageReason r) {
  put(*outage_, {t.seconds(), static_cast<double>(static_cast<int>(r))});
}

// ---------------------------------------------------------------------------

namespace {
const std::vector<std::string>& magnavColumns() {
  static const std::vector<std::string> c{
      "tt",       "lat",     "lon",      "alt",      "roll",      "pitch",    "yaw",    "vn",      "ve",     "vd",
      "ins_lat",  "ins_lon", "ins_alt",  "ins_roll", "ins_pitch", "ins_yaw",  "ins_vn", "ins_ve",  "ins_vd", "baro",
      "mag_1_uc", "mag_1_c", "flux_a_x", "flux_a_y", "flux_a_z",  "flux_a_t", "igrf",   "diurnal", "line",   "dt"};
  return c;
}
}  // namespace

Result<std::unique_ptr<MagnavExportWriter>> MagnavExportWriter::create(const std::string& path,
                                                                       const sim::Scenario& s) {
  const double ratio = s.truth_rate_Hz / s.scalar_mag.rate_Hz;
  if (std::abs(ratio - std::round(ratio)) > 1e-9 || ratio < 1.0 - 1e-9)
    return Error{"MagNav.jl export: truth_rate_Hz " + std::to_string(s.truth_rate_Hz) +
                 " must be a multiple of scalar_mag.rate_Hz " + std::to_string(s.scalar_mag.rate_Hz) +
                 " (one row per magnetometer sample needs the truth at that time)"};
  std::unique_ptr<MagnavExportWriter> out(new MagnavExportWriter(path, 1.0 / s.scalar_mag.rate_Hz));
  out->cols_.resize(magnavColumns().size());
  return out;
}

// At 10 Hz an hour is 36 000 rows: the columns are kept and written as true
// 1-D datasets at the end, as MagNav.jl reads them.
Result<void> MagnavExportWriter::finish(bool complete) {
  if (!status_) return status_;
  FlatColumns f;
  f.path = path_;
  f.tt = Eigen::Map<const VecX>(cols_[0].data(), static_cast<Eigen::Index>(cols_[0].size()));
  for (std::size_t k = 1; k < cols_.size(); ++k)
    f.columns.emplace_back(magnavColumns()[k],
                           Eigen::Map<const VecX>(cols_[k].data(), static_cast<Eigen::Index>(cols_[k].size())));
  return io::writeFlatColumns(path_, f, complete);
}

void MagnavExportWriter::truth(const TruthSample& t, const Vec3& e, const ins::NavState& i, std::size_t leg) {
  truth_ = t;
  euler_ = e;
  ins_ = i;
  leg_ = leg;
  have_truth_ = true;
}

void MagnavExportWriter::scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& terms) {
  scalar_ = s;
  terms_ = terms;
  have_scalar_ = true;
}

void MagnavExportWriter::baro(const BaroSample& s, double, double) { baro_ = s.alt_m; }

void MagnavExportWriter::vectorMag(const VectorMagSample& v, const Vec3&, const Vec3&) {
  if (!status_ || !have_scalar_ || !have_truth_ || truth_.t != v.t || scalar_.t != v.t) {
    if (status_ && (truth_.t != v.t || scalar_.t != v.t))
      status_ = Error{"MagNav.jl export: no truth sample at t = " + std::to_string(v.t.seconds()) + " s"};
    return;
  }
  const double d = c::kRadToDeg;
  const Vec3 ie = geo::dcmToEuler(ins_.C_n_b());
  const double row[] = {v.t.seconds(),
                        truth_.lat_rad * d,
                        truth_.lon_rad * d,
                        truth_.h_m,
                        euler_.x() * d,
                        euler_.y() * d,
                        euler_.z() * d,
                        truth_.v_eb_n.x(),
                        truth_.v_eb_n.y(),
                        truth_.v_eb_n.z(),
                        ins_.lla.lat_rad * d,
                        ins_.lla.lon_rad * d,
                        ins_.lla.h_m,
                        ie.x() * d,
                        ie.y() * d,
                        ie.z() * d,
                        ins_.v_eb_n.x(),
                        ins_.v_eb_n.y(),
                        ins_.v_eb_n.z(),
                        baro_,
                        scalar_.value_nT,
                        scalar_.value_nT - terms_.aircraft_nT,
                        v.B_b_nT.x(),
                        v.B_b_nT.y(),
                        v.B_b_nT.z(),
                        v.B_b_nT.norm(),
                        terms_.main_nT,
                        terms_.temporal_nT + terms_.diurnal_nT,
                        static_cast<double>(leg_),
                        dt_};
  for (std::size_t k = 0; k < cols_.size(); ++k) cols_[k].push_back(row[k]);
}

void SinkPair::imu(const ImuSample& m) {
  if (a_) a_->imu(m);
  if (b_) b_->imu(m);
}
void SinkPair::truth(const TruthSample& t, const Vec3& e, const ins::NavState& i, std::size_t leg) {
  if (a_) a_->truth(t, e, i, leg);
  if (b_) b_->truth(t, e, i, leg);
}
void SinkPair::scalarMag(const ScalarMagSample& s, const sim::ScalarMagTerms& terms) {
  if (a_) a_->scalarMag(s, terms);
  if (b_) b_->scalarMag(s, terms);
}
void SinkPair::vectorMag(const VectorMagSample& s, const Vec3& e, const Vec3& a) {
  if (a_) a_->vectorMag(s, e, a);
  if (b_) b_->vectorMag(s, e, a);
}
void SinkPair::baro(const BaroSample& s, double t, double b) {
  if (a_) a_->baro(s, t, b);
  if (b_) b_->baro(s, t, b);
}

void SinkPair::baseStation(const sim::BaseStationSample& b) {
  if (a_) a_->baseStation(b);
  if (b_) b_->baseStation(b);
}
void SinkPair::fix(const PositionFix& f) {
  if (a_) a_->fix(f);
  if (b_) b_->fix(f);
}
void SinkPair::fixOutage(Time t, sim::FixOutageReason r) {
  if (a_) a_->fixOutage(t, r);
  if (b_) b_->fixOutage(t, r);
}

}  // namespace magvis::session
