#include "magvis/io/solution_writer.hpp"

#include "magvis/core/constants.hpp"
#include "magvis/geo/attitude.hpp"

namespace magvis::io {

namespace {
const std::vector<std::string> kColumns{"t_s",          "lat_rad",
                                        "lon_rad",      "h_m",
                                        "vn",           "ve",
                                        "vd",           "roll",
                                        "pitch",        "yaw",
                                        "sigma_n_m",    "sigma_e_m",
                                        "sigma_d_m",    "sigma_vn",
                                        "sigma_ve",     "sigma_vd",
                                        "sigma_roll",   "sigma_pitch",
                                        "sigma_yaw",    "mag_bias_nT",
                                        "health",       "mag_innovation_nT",
                                        "mag_sqrt_s_nT"};
}

Result<std::unique_ptr<SolutionWriter>> SolutionWriter::create(const std::string& h5_path, const std::string& csv_path,
                                                               std::size_t csv_every) {
  PartialFile partial(h5_path);
  auto f = H5File::open(partial.partialPath(), H5File::Mode::kTruncate);
  if (!f) return f.error();
  auto w = H5RowWriter::create(*f, "/solution", kColumns.size(), kColumns);
  if (!w) return w.error();
  std::unique_ptr<SolutionWriter> out(
      new SolutionWriter(std::move(partial), std::move(*f), std::make_unique<H5RowWriter>(std::move(*w))));
  if (auto r = out->file_->writeStringAttribute("/", "format", "magvis-solution"); !r) return r.error();
  out->csv_every_ = csv_every;
  if (csv_every > 0) {
    if (auto r = out->csv_.open(csv_path); !r) return r.error();
    out->csv_.stream().precision(10);
    out->csv_ << "t_s,lat_deg,lon_deg,h_m,vn,ve,vd,roll_deg,pitch_deg,yaw_deg,sigma_n_m,sigma_e_m,sigma_d_m,sigma_vn,"
                 "sigma_ve,sigma_vd,sigma_roll_deg,sigma_pitch_deg,sigma_yaw_deg,mag_bias_nT,health,"
                 "mag_innovation_nT,mag_sqrt_s_nT\n";
  }
  return out;
}

Result<void> SolutionWriter::write(const Solution& s, double mag_innovation_nT, double mag_sqrt_s_nT) {
  if (!h5_) return Error{h5_file_.path() + ": written after finish()"};
  const Vec3 e = geo::dcmToEuler(s.state.C_n_b());
  const double row[] = {s.t.seconds(),
                        s.state.lla.lat_rad,
                        s.state.lla.lon_rad,
                        s.state.lla.h_m,
                        s.state.v_eb_n.x(),
                        s.state.v_eb_n.y(),
                        s.state.v_eb_n.z(),
                        e.x(),
                        e.y(),
                        e.z(),
                        s.sigma[0],
                        s.sigma[1],
                        s.sigma[2],
                        s.sigma[3],
                        s.sigma[4],
                        s.sigma[5],
                        s.sigma[6],
                        s.sigma[7],
                        s.sigma[8],
                        s.mag_bias_nT,
                        static_cast<double>(s.health),
                        mag_innovation_nT,
                        mag_sqrt_s_nT};
  if (auto w = h5_->append(row); !w) return w;
  if (csv_every_ > 0 && rows_ % csv_every_ == 0) {
    const double d = constants::kRadToDeg;
    csv_ << row[0] << ',' << row[1] * d << ',' << row[2] * d;
    for (int k = 3; k < 7; ++k) csv_ << ',' << row[k];
    for (int k = 7; k < 10; ++k) csv_ << ',' << row[k] * d;
    for (int k = 10; k < 16; ++k) csv_ << ',' << row[k];
    for (int k = 16; k < 19; ++k) csv_ << ',' << row[k] * d;
    csv_ << ',' << row[19] << ',' << s.health << ',' << row[21] << ',' << row[22] << '\n';
  }
  ++rows_;
  return {};
}

Result<void> SolutionWriter::finish() {
  if (!h5_) return Error{h5_file_.path() + ": finished twice"};
  if (auto r = h5_->flush(); !r) return r;
  h5_.reset();  // closes the dataset, and with it the file
  file_.reset();
  if (auto r = h5_file_.commit(); !r) return r;
  if (csv_every_ > 0) return csv_.commit();
  return {};
}

}  // namespace magvis::io
