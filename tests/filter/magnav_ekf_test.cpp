// MagNav.jl-compatible open-loop EKF and CRLB (filter/magnav_ekf.hpp):
// analytic checks first, then MagNav.jl's own test vectors (grid.h5, ekf.h5).
#include "magvis/filter/magnav_ekf.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>

#include "magvis/core/constants.hpp"
#include "magvis/io/h5.hpp"
#include "support/test_data.hpp"

// Counts heap allocations (operator new, and malloc — Eigen's allocator —
// through --wrap=malloc on this executable).
#include "support/alloc_hook_malloc.hpp"

namespace magvis::filter::magnav {

namespace {

namespace c = constants;

// A map whose bilinear interpolant is exactly v = a + b·lat + c·lon + d·lat·lon.
mag::Map bilinearMap() {
  mag::MapGrid g;
  g.lat0_rad = 0.6;
  g.lon0_rad = -1.6;
  g.dlat_rad = g.dlon_rad = 2e-4;
  g.ny = 30;
  g.nx = 40;
  for (int i = 0; i < g.ny; ++i)
    for (int j = 0; j < g.nx; ++j) {
      const double dlat = i * g.dlat_rad, dlon = j * g.dlon_rad;
      g.values_nT.push_back(50.0 + 3e5 * dlat - 2e5 * dlon + 4e8 * dlat * dlon);
    }
  return *mag::Map::create(g);
}

NavPoint pointAt(double lat, double lon) {
  NavPoint p;
  p.lat_rad = lat;
  p.lon_rad = lon;
  p.alt_m = 300.0;
  p.v_n = Vec3(200.0, 50.0, 0.0);
  p.f_n = Vec3(0.0, 0.0, -9.8);
  return p;
}

}  // namespace

TEST(MagnavEkf, JacobianIsTheDerivativeOfTheMeasurement) {
  const mag::Map m = bilinearMap();
  const NavPoint p = pointAt(0.6 + 10.3 * 2e-4, -1.6 + 17.6 * 2e-4);
  StateVec x = StateVec::Zero();
  x(0) = 1.1e-4;  // moves the point by ~half a cell
  x(1) = -0.7e-4;
  x(2) = 5.0;
  x(17) = 2.5;
  const auto h = mapMeasurement(m, p, x);
  const auto H = mapJacobian(m, p, x);
  ASSERT_TRUE(h && H);
  const double lat = p.lat_rad + x(0) - 0.6, lon = p.lon_rad + x(1) + 1.6;
  EXPECT_NEAR(*h, 50.0 + 3e5 * lat - 2e5 * lon + 4e8 * lat * lon + 2.5, 1e-9);
  EXPECT_NEAR((*H)(0), 3e5 + 4e8 * lon, 1e-6);
  EXPECT_NEAR((*H)(1), -2e5 + 4e8 * lat, 1e-6);
  EXPECT_EQ((*H)(17), 1.0);
  EXPECT_EQ(H->segment<15>(2).norm(), 0.0);  // altitude (2-D map) and the rest
  // Central differences of h in every state agree with H.
  for (int k = 0; k < kNumStates; ++k) {
    const double step = k < 2 ? 1e-7 : 1e-3;
    StateVec xp = x, xm = x;
    xp(k) += step;
    xm(k) -= step;
    const double num = (*mapMeasurement(m, p, xp) - *mapMeasurement(m, p, xm)) / (2.0 * step);
    EXPECT_NEAR(num, (*H)(k), 1e-6 * std::max(1.0, std::abs((*H)(k)))) << "state " << k;
  }
  // Off the map: no value, no Jacobian.
  x(0) = 1.0;
  EXPECT_FALSE(mapMeasurement(m, p, x));
  EXPECT_FALSE(mapJacobian(m, p, x));
}

TEST(MagnavEkf, UpdateIsTheScalarKalmanUpdate) {
  const mag::Map m = bilinearMap();
  const NavPoint p = pointAt(0.6 + 10.3 * 2e-4, -1.6 + 17.6 * 2e-4);
  const StateCov P0 = magnavP0(p.lat_rad);
  const StateCov Qd = ins::magnav::magnavQd(kNumStates, 1.0);
  EkfOptions o;
  o.R_nT2 = 4.0;
  o.dt_s = 1.0;
  OpenLoopEkf f(P0, Qd, o);
  const double z = *mapMeasurement(m, p, StateVec::Zero()) + 7.0;
  ASSERT_TRUE(f.update(m, p, z));
  const MeasRow H = *mapJacobian(m, p, StateVec::Zero());
  const double S = (H * P0 * H.transpose())(0) + o.R_nT2;
  const StateVec K = P0 * H.transpose() / S;
  EXPECT_DOUBLE_EQ(f.residual(), 7.0);
  EXPECT_DOUBLE_EQ(f.innovationVariance(), S);
  EXPECT_LT((f.x() - K * 7.0).norm(), 1e-15 * (K * 7.0).norm());
  const StateCov P1 = (StateCov::Identity() - K * H) * P0;
  EXPECT_LT((f.P() - P1).norm(), 1e-14 * P1.norm());
  EXPECT_EQ((f.P() - f.P().transpose()).norm(), 0.0);
  // Propagation: x ← Φ x, P ← Φ P Φᵀ + Q_d, still exactly symmetric.
  const StateCov Phi = transition(p, o);
  const StateVec x2 = Phi * f.x();
  const StateCov P2 = Phi * f.P() * Phi.transpose() + Qd;
  f.propagate(p);
  EXPECT_LT((f.x() - x2).norm(), 1e-14 * x2.norm());
  EXPECT_LT((f.P() - P2).norm(), 1e-14 * P2.norm());
  EXPECT_EQ((f.P() - f.P().transpose()).norm(), 0.0);
  // Off the map the update is refused and nothing changes.
  const StateCov before = f.P();
  EXPECT_FALSE(f.update(m, pointAt(0.0, 0.0), z));
  EXPECT_EQ((f.P() - before).norm(), 0.0);
}

// At 10 Hz the transition is the block-triangular series and the propagation
// skips the zero blocks: both equal the dense forms (Eigen's exp of the
// dynamic-size F, Φ P Φᵀ + Q_d) to rounding, for both F[7,3] variants.
TEST(MagnavEkf, TenHertzTransitionAndPropagationEqualTheDenseForms) {
  NavPoint p = pointAt(0.6 + 10.3 * 2e-4, -1.6 + 17.6 * 2e-4);
  p.f_n = Vec3(0.7, -1.9, -9.7);
  p.C_n_b = Quat(Eigen::AngleAxisd(0.9, Vec3(1, -2, 3).normalized())).toRotationMatrix();
  for (const auto term : {ins::magnav::TiltHeightTerm::kCorrect, ins::magnav::TiltHeightTerm::kMagnavIssue299}) {
    EkfOptions o;
    o.dt_s = 0.1;
    o.tilt_height_term = term;
    const StateCov Phi = transition(p, o);
    const StateCov ref(ins::magnav::pinsonPhi(kNumStates, pinsonPoint(p), o.dt_s, o.taus, o.baro_gains, term));
    EXPECT_LE((Phi - ref).cwiseAbs().maxCoeff(), 2e-15 * ref.cwiseAbs().maxCoeff());
    EXPECT_EQ(ins::magnav::pinsonF18(pinsonPoint(p), o.taus, o.baro_gains, term),
              StateCov(ins::magnav::pinsonF(kNumStates, pinsonPoint(p), o.taus, o.baro_gains, term)));
    const mag::Map m = bilinearMap();
    const StateCov Qd(ins::magnav::magnavQd(kNumStates, o.dt_s));
    OpenLoopEkf f(magnavP0(p.lat_rad), Qd, o);
    ASSERT_TRUE(f.update(m, p, *mapMeasurement(m, p, StateVec::Zero()) + 3.0));
    const StateVec x2 = ref * f.x();
    const StateCov P2 = ref * f.P() * ref.transpose() + Qd;
    f.propagate(p);
    EXPECT_LT((f.x() - x2).norm(), 1e-14 * x2.norm());
    EXPECT_LT((f.P() - P2).cwiseAbs().maxCoeff(), 1e-14 * P2.cwiseAbs().maxCoeff());
    EXPECT_EQ((f.P() - f.P().transpose()).norm(), 0.0);
    // The filter loop at 10 Hz allocates nothing.
    const std::size_t before = test::g_allocations;
    for (int k = 0; k < 10; ++k) {
      (void)f.update(m, p, *mapMeasurement(m, p, StateVec::Zero()) + 1.0);
      f.propagate(p);
    }
    EXPECT_EQ(test::g_allocations - before, 0u);
  }
}

TEST(MagnavEkf, OffMapStepsOnlyPropagate) {
  const mag::Map m = bilinearMap();
  std::vector<NavPoint> traj;
  std::vector<double> z;
  for (int t = 0; t < 5; ++t) {
    traj.push_back(pointAt(0.6 + (5.0 + t) * 2e-4, t == 2 ? 0.0 : -1.6 + 10.0 * 2e-4));
    z.push_back(t == 3 ? std::nan("") : 60.0);
  }
  EkfOptions o;
  o.dt_s = 1.0;
  const auto steps = ekf(traj, z, m, magnavP0(0.6), ins::magnav::magnavQd(kNumStates, 1.0), o);
  ASSERT_EQ(steps.size(), 5u);
  EXPECT_TRUE(steps[0].updated);
  EXPECT_FALSE(steps[2].updated);  // off the map
  EXPECT_FALSE(steps[3].updated);  // no measurement
  EXPECT_TRUE(steps[4].updated);
  EXPECT_EQ(steps[2].residual_nT, 0.0);
  const auto bound = crlb(traj, m, magnavP0(0.6), ins::magnav::magnavQd(kNumStates, 1.0), o);
  EXPECT_FALSE(bound[2].updated);
  EXPECT_TRUE(bound[3].updated);
  EXPECT_EQ(bound[3].x.norm(), 0.0);
}

// ---------------------------------------------------------------------------
// MagNav.jl test vectors (tests/data/magnavjl, see tests/data/PROVENANCE.md).

namespace {

struct Reference {
  mag::Map map;
  std::vector<NavPoint> traj, ins;
  std::vector<double> mag_1_c;
  double dt = 0.0;
  ins::magnav::Taus taus;
};

// Trajectory group of traj.h5 / ins.h5: degrees → radians as MagNav.jl does
// when it builds its Traj/INS structs; Cnb is 3×3×N in MATLAB index order.
std::vector<NavPoint> readTrajectory(const io::H5File& f, const std::string& group) {
  auto vec = [&](const char* name) { return f.read(group + "/" + name)->data; };
  const auto lat = vec("lat"), lon = vec("lon"), alt = vec("alt");
  const auto vn = vec("vn"), ve = vec("ve"), vd = vec("vd");
  const auto fn = vec("fn"), fe = vec("fe"), fd = vec("fd");
  const auto Cnb = *f.read(group + "/Cnb");
  std::vector<NavPoint> out(lat.size());
  for (std::size_t k = 0; k < lat.size(); ++k) {
    NavPoint& p = out[k];
    p.lat_rad = lat[k] * c::kDegToRad;
    p.lon_rad = lon[k] * c::kDegToRad;
    p.alt_m = alt[k];
    p.v_n = Vec3(vn[k], ve[k], vd[k]);
    p.f_n = Vec3(fn[k], fe[k], fd[k]);
    for (std::size_t i = 0; i < 3; ++i)
      for (std::size_t j = 0; j < 3; ++j) p.C_n_b(static_cast<int>(i), static_cast<int>(j)) = Cnb.at({i, j, k});
  }
  return out;
}

// map.h5 `map_data`: map ny×nx (rows = yy latitudes, columns = xx longitudes,
// degrees), uniform axes.
mag::Map readMap(const io::H5File& f) {
  const auto values = *f.read("map_data/map");
  const auto xx = f.read("map_data/xx")->data, yy = f.read("map_data/yy")->data;
  mag::MapGrid g;
  g.ny = static_cast<int>(yy.size());
  g.nx = static_cast<int>(xx.size());
  EXPECT_EQ(values.dims[0], yy.size());
  EXPECT_EQ(values.dims[1], xx.size());
  g.lat0_rad = yy.front() * c::kDegToRad;
  g.lon0_rad = xx.front() * c::kDegToRad;
  g.dlat_rad = (yy.back() - yy.front()) / (g.ny - 1) * c::kDegToRad;
  g.dlon_rad = (xx.back() - xx.front()) / (g.nx - 1) * c::kDegToRad;
  g.alt_m = *f.readScalar("map_data/alt");
  g.values_nT = values.data;
  return *mag::Map::create(g, f.path());
}

StateCov toCov(const io::H5Array& a, std::size_t k) {
  StateCov P;
  for (std::size_t i = 0; i < 18; ++i)
    for (std::size_t j = 0; j < 18; ++j)
      P(static_cast<int>(i), static_cast<int>(j)) = a.dims.size() == 3 ? a.at({i, j, k}) : a.at({i, j});
  return P;
}

StateVec toState(const io::H5Array& a, std::size_t k) {
  StateVec x;
  for (std::size_t i = 0; i < 18; ++i) x(static_cast<int>(i)) = a.dims.size() == 2 ? a.at({i, k}) : a.data[i];
  return x;
}

template <typename M>
double relErr(const M& a, const M& ref) {
  return (a - ref).norm() / ref.norm();
}

// Unit-free comparison: error of each element scaled by the reference's own
// standard deviations, max |ΔP_ij| / √(P_ii P_jj), and for x max |Δx_i| / σ_i.
double scaledCovErr(const StateCov& P, const StateCov& ref) {
  const StateVec s = ref.diagonal().cwiseSqrt();
  return ((P - ref).array() / (s * s.transpose()).array()).abs().maxCoeff();
}
double scaledStateErr(const StateVec& x, const StateVec& ref, const StateCov& Pref) {
  return ((x - ref).array() / Pref.diagonal().cwiseSqrt().array()).abs().maxCoeff();
}

}  // namespace

TEST(MagnavEkfConformance, GridMeasurementModel) {
  MAGVIS_TEST_DATA(map_path, "magnavjl/map.h5");
  MAGVIS_TEST_DATA(grid_path, "magnavjl/grid.h5");
  MAGVIS_TEST_DATA(traj_path, "magnavjl/traj.h5");
  auto mf = io::H5File::open(map_path);
  auto gf = io::H5File::open(grid_path);
  auto tf = io::H5File::open(traj_path);
  ASSERT_TRUE(mf && gf && tf);
  const mag::Map map = readMap(*mf);
  const NavPoint p = readTrajectory(*tf, "traj").front();
  const StateVec x = toState(*gf->read("grid_data/x"), 0);
  const auto grad = gf->read("grid_data/grad")->data;  // [∂/∂lon, ∂/∂lat] at the point itself
  const auto H_ref = toState(*gf->read("grid_data/H"), 0);
  const double h_ref = *gf->readScalar("grid_data/h"), itp_ref = *gf->readScalar("grid_data/itp_map");
  auto rel = [](double a, double b) { return std::abs(a - b) / std::abs(b); };

  // Map value and gradient at traj sample 1 (no state): h and H with x = 0.
  const auto h0 = mapMeasurement(map, p, StateVec::Zero());
  const auto H0 = mapJacobian(map, p, StateVec::Zero());
  ASSERT_TRUE(h0 && H0);
  EXPECT_LT(rel(*h0, itp_ref), 1e-9);
  EXPECT_LT(rel((*H0)(0), grad[1]), 1e-9);
  EXPECT_LT(rel((*H0)(1), grad[0]), 1e-9);
  // h and H at INS + the state's position error (x moves the point into other cells).
  const auto h = mapMeasurement(map, p, x);
  const auto H = mapJacobian(map, p, x);
  ASSERT_TRUE(h && H);
  EXPECT_LT(rel(*h, h_ref), 1e-9);
  EXPECT_LT(relErr(StateVec(H->transpose()), H_ref), 1e-9);
  EXPECT_EQ((*H)(2), H_ref(2));
  EXPECT_EQ((*H)(17), 1.0);
  std::printf("grid: value %.3g, grad lat %.3g lon %.3g, h %.3g, H %.3g (relative)\n", rel(*h0, itp_ref),
              rel((*H0)(0), grad[1]), rel((*H0)(1), grad[0]), rel(*h, h_ref), relErr(StateVec(H->transpose()), H_ref));
}

class MagnavEkfReference : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* names[] = {"ekf.h5", "ins.h5", "traj.h5", "map.h5", "params.h5"};
    for (const char* n : names) {
      MAGVIS_TEST_DATA(path, std::string("magnavjl/") + n);
    }
    auto open = [](const char* n) {
      auto f = io::H5File::open(::magvis::test::testData(std::string("magnavjl/") + n));
      EXPECT_TRUE(f) << f.error().message;
      return std::move(f).value();
    };
    const io::H5File ekf_f = open("ekf.h5"), ins_f = open("ins.h5"), traj_f = open("traj.h5"), map_f = open("map.h5"),
                     par_f = open("params.h5");
    map_ = std::make_unique<mag::Map>(readMap(map_f));
    ins_ = readTrajectory(ins_f, "ins_data");
    traj_ = readTrajectory(traj_f, "traj");
    z_ = traj_f.read("traj/mag_1_c")->data;
    P0_ = toCov(*ekf_f.read("ekf_data/P0"), 0);
    Qd_ = toCov(*ekf_f.read("ekf_data/Qd"), 0);
    x_out_ = *ekf_f.read("ekf_data/x_out");
    P_out_ = *ekf_f.read("ekf_data/P_out");
    crlb_P_ = *ekf_f.read("ekf_data/crlb_P");
    o_.R_nT2 = *ekf_f.readScalar("ekf_data/R");
    o_.dt_s = *par_f.readScalar("params/dt");
    o_.taus.baro_tau_s = *par_f.readScalar("params/baro_tau");
    o_.taus.acc_tau_s = *par_f.readScalar("params/acc_tau");
    o_.taus.gyro_tau_s = *par_f.readScalar("params/gyro_tau");
    o_.taus.fogm_tau_s = *par_f.readScalar("params/meas_tau");
    auto p = [&](const char* n) { return *par_f.readScalar(std::string("params/") + n); };
    p0_.init_pos_sigma_m = p("init_pos_sigma");
    p0_.init_alt_sigma_m = p("init_alt_sigma");
    p0_.init_vel_sigma_mps = p("init_vel_sigma");
    p0_.init_att_sigma_rad = p("init_att_sigma");
    p0_.ha_sigma_m = p("ha_sigma");
    p0_.a_hat_sigma_mps2 = p("a_hat_sigma");
    p0_.acc_sigma_mps2 = p("acc_sigma");
    p0_.gyro_sigma_radps = p("gyro_sigma");
    p0_.fogm_sigma_nT = p("meas_sigma");
    qd_.vrw_sigma = std::sqrt(p("VRW_var"));
    qd_.arw_sigma = std::sqrt(p("ARW_var"));
    qd_.baro_sigma = p("baro_std");
    qd_.acc_sigma = p("acc_sigma");
    qd_.gyro_sigma = p("gyro_sigma");
    qd_.fogm_sigma = p("meas_sigma");
  }

  std::unique_ptr<mag::Map> map_;
  std::vector<NavPoint> ins_, traj_;
  std::vector<double> z_;
  StateCov P0_, Qd_;
  io::H5Array x_out_, P_out_, crlb_P_;
  EkfOptions o_;
  P0Params p0_;
  ins::magnav::QdParams qd_;
};

TEST_F(MagnavEkfReference, ModelMatrices) {
  // create_P0 at the first true latitude and create_Qd with params.h5.
  const StateCov P0 = magnavP0(traj_.front().lat_rad, p0_);
  const StateCov Qd = StateCov(ins::magnav::magnavQd(kNumStates, o_.dt_s, qd_, o_.taus));
  std::printf("P0 rel %.3g, Qd rel %.3g, scaled P0 %.3g\n", relErr(P0, P0_), relErr(Qd, Qd_), scaledCovErr(P0, P0_));
  EXPECT_LT(scaledCovErr(P0, P0_), 1e-9);
  EXPECT_LT(relErr(Qd, Qd_), 1e-9);
  EXPECT_LT(((Qd - Qd_).diagonal().array() / Qd_.diagonal().array()).abs().maxCoeff(), 1e-9);
}

// The reference was made with MagNav.jl's F[7,3] = −v_E²/R² (issue #299):
// with that element the EKF reproduces x_out and P_out to the README's
// tolerances (x 1e-6, P 1e-8 relative, Frobenius) at the first and the last
// step. With the correct −v_E/R² the first step is the same (it precedes any
// propagation) and the last differs by a small, stated amount (measured: x
// 2.2e-2 relative, dominated by the altitude error x₂, i.e. 4e-5 of its σ; P
// 3.0e-5 relative, at most 0.9 % of √(P_ii P_jj)).
TEST_F(MagnavEkfReference, EkfMatchesReference) {
  EkfOptions o = o_;
  o.tilt_height_term = ins::magnav::TiltHeightTerm::kMagnavIssue299;
  const auto as_ref = ekf(ins_, z_, *map_, P0_, Qd_, o);
  const auto correct = ekf(ins_, z_, *map_, P0_, Qd_, o_);
  ASSERT_EQ(as_ref.size(), ins_.size());
  ASSERT_EQ(correct.size(), ins_.size());
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t t = k == 0 ? 0 : ins_.size() - 1;
    const StateVec xr = toState(x_out_, k);
    const StateCov Pr = toCov(P_out_, k);
    const EkfStep& a = as_ref[t];
    const EkfStep& b = correct[t];
    EXPECT_TRUE(a.updated && b.updated);
    std::printf("ekf step %3zu, F[7,3] of issue #299: x rel %.3g (max %.3g σ), P rel %.3g (max %.3g of σσ)\n", t + 1,
                relErr(a.x, xr), scaledStateErr(a.x, xr, Pr), relErr(a.P, Pr), scaledCovErr(a.P, Pr));
    std::printf("ekf step %3zu, correct F[7,3]:     x rel %.3g (max %.3g σ), P rel %.3g (max %.3g of σσ)\n", t + 1,
                relErr(b.x, xr), scaledStateErr(b.x, xr, Pr), relErr(b.P, Pr), scaledCovErr(b.P, Pr));
    EXPECT_LT(relErr(a.x, xr), 1e-6) << "step " << t + 1;
    EXPECT_LT(relErr(a.P, Pr), 1e-8) << "step " << t + 1;
    EXPECT_LT(scaledStateErr(a.x, xr, Pr), 1e-6);
    EXPECT_LT(scaledCovErr(a.P, Pr), 1e-5);
    EXPECT_EQ((a.P - a.P.transpose()).norm(), 0.0);
    if (k == 0) {
      EXPECT_EQ((a.x - b.x).norm(), 0.0);
      EXPECT_EQ((a.P - b.P).norm(), 0.0);
    } else {
      EXPECT_GT(relErr(b.x, xr), 1e-6);  // the reference really has the issue-#299 element
      EXPECT_GT(relErr(b.P, Pr), 1e-8);
      EXPECT_LT(relErr(b.x, xr), 5e-2);
      EXPECT_LT(relErr(b.P, Pr), 1e-4);
      EXPECT_LT(scaledStateErr(b.x, xr, Pr), 1e-4);
      EXPECT_LT(scaledCovErr(b.P, Pr), 2e-2);
    }
  }
}

// crlb_P: the same recursion about the true trajectory (traj.h5), H at the
// truth, no state. Same finding (measured with the correct element: 3.0e-5
// relative at the last step).
TEST_F(MagnavEkfReference, CrlbMatchesReference) {
  EkfOptions o = o_;
  o.tilt_height_term = ins::magnav::TiltHeightTerm::kMagnavIssue299;
  const auto as_ref = crlb(traj_, *map_, P0_, Qd_, o);
  const auto correct = crlb(traj_, *map_, P0_, Qd_, o_);
  ASSERT_EQ(as_ref.size(), traj_.size());
  for (std::size_t k = 0; k < 2; ++k) {
    const std::size_t t = k == 0 ? 0 : traj_.size() - 1;
    const StateCov Pr = toCov(crlb_P_, k);
    const StateCov& Pa = as_ref[t].P;
    const StateCov& Pb = correct[t].P;
    std::printf(
        "crlb step %3zu: F[7,3] of issue #299: P rel %.3g (max %.3g of σσ); correct F[7,3]: P rel %.3g (max %.3g)\n",
        t + 1, relErr(Pa, Pr), scaledCovErr(Pa, Pr), relErr(Pb, Pr), scaledCovErr(Pb, Pr));
    EXPECT_LT(relErr(Pa, Pr), 1e-8) << "step " << t + 1;
    EXPECT_LT(scaledCovErr(Pa, Pr), 1e-5);
    EXPECT_EQ(as_ref[t].x.norm(), 0.0);
    if (k == 1) {
      EXPECT_GT(relErr(Pb, Pr), 1e-8);
      EXPECT_LT(relErr(Pb, Pr), 1e-4);
    }
  }
  // The bound is not the filter's P (H at the truth, not at INS + x): the
  // reference's crlb_P and P_out differ by 3.5e-8 relative at the last step,
  // more than the tolerance our bound meets.
  EXPECT_GT(relErr(as_ref.back().P, toCov(P_out_, 1)), 1e-8);
}

// The two F[7,3] variants of the compat model differ in that element only.
TEST(MagnavEkf, Issue299VariantChangesOneElement) {
  const NavPoint p = pointAt(0.68, -1.66);
  const auto q = pinsonPoint(p);
  const MatX Fc = ins::magnav::pinsonF(kNumStates, q);
  const MatX Fb = ins::magnav::pinsonF(kNumStates, q, {}, {}, ins::magnav::TiltHeightTerm::kMagnavIssue299);
  const double R = ins::magnav::kEarthRadius, ve = p.v_n.y();
  EXPECT_DOUBLE_EQ(Fc(6, 2), -ve / (R * R));
  EXPECT_DOUBLE_EQ(Fb(6, 2), -ve * ve / (R * R));
  MatX d = Fb - Fc;
  d(6, 2) = 0.0;
  EXPECT_EQ(d.norm(), 0.0);
}

}  // namespace magvis::filter::magnav
