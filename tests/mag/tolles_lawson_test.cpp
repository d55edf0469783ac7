#include "magvis/mag/tolles_lawson.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>

#include "magvis/io/h5.hpp"
#include "magvis/sim/calibration_flight.hpp"
#include "support/test_data.hpp"

// Counts heap allocations, to show the streaming compensator makes none per
// sample: operator new (support/alloc_hook.hpp), and malloc (Eigen's
// allocator) through the linker's --wrap=malloc on this test executable.
#include "support/alloc_hook_malloc.hpp"

namespace magvis::mag {

namespace {

VecX toVec(const io::H5Array& a) {
  return Eigen::Map<const VecX>(a.data.data(), static_cast<Eigen::Index>(a.data.size()));
}

// HDF5.jl writes Julia's column-major n×m as a dataset of dims (m, n) or
// (n, m) depending on the writer; A_a is stored with dims {1000, 18} and the
// data laid out column-major (all of column 1 first). Detect by the known size.
MatX toMat(const io::H5Array& a, Eigen::Index rows, Eigen::Index cols) {
  MatX M(rows, cols);
  const bool row_major = a.dims.size() == 2 && a.dims[0] == static_cast<std::size_t>(rows);
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j)
      M(i, j) = row_major ? a.data[static_cast<std::size_t>(i * cols + j)]
                          : a.data[static_cast<std::size_t>(j * rows + i)];
  return M;
}

struct TlData {
  VecX x, y, z, uc, coef, comp, comp_d, c, c_d, uc_f_t;
  MatX A, A_f_t;
};

TlData loadTl(const std::string& path) {
  auto f = io::H5File::open(path);
  EXPECT_TRUE(f.ok()) << (f ? "" : f.error().message);
  auto get = [&](const char* name) {
    auto r = f->read(std::string("/TL_data/") + name);
    EXPECT_TRUE(r.ok()) << name;
    return r.value();
  };
  TlData d;
  d.x = toVec(get("flux_a_x"));
  d.y = toVec(get("flux_a_y"));
  d.z = toVec(get("flux_a_z"));
  d.uc = toVec(get("mag_1_uc"));
  d.coef = toVec(get("TL_a_1"));
  d.comp = toVec(get("mag_1_comp"));
  d.comp_d = toVec(get("mag_1_comp_d"));
  d.c = toVec(get("mag_1_c"));
  d.c_d = toVec(get("mag_1_c_d"));
  d.uc_f_t = toVec(get("mag_1_uc_f_t"));
  d.A = toMat(get("A_a"), 1000, 18);
  d.A_f_t = toMat(get("A_a_f_t"), 960, 18);
  return d;
}

}  // namespace

// ---------------------------------------------------------------------------
// Terms and columns

TEST(TollesLawsonTerms, ColumnCountsAndNamesFollowMagnav) {
  EXPECT_EQ(TlTerms{}.columns(), 18);
  auto t = parseTlTerms({"permanent", "induced5", "eddy8", "bias"});
  ASSERT_TRUE(t.ok());
  EXPECT_EQ(t->columns(), 3 + 5 + 8 + 1);
  const auto names = tlColumnNames(*t);
  ASSERT_EQ(names.size(), 17u);
  EXPECT_EQ(names[3], "Bx_hat*Bx");
  EXPECT_EQ(names[7], "By_hat*Bz");
  EXPECT_EQ(names[8], "Bx_hat*dBx");
  EXPECT_EQ(names[15], "Bz_hat*dBy");
  EXPECT_EQ(names[16], "bias");
  EXPECT_EQ(tlTermNames(*t), (std::vector<std::string>{"permanent", "induced5", "eddy8", "bias"}));
  auto all = parseTlTerms({"p", "i3", "e3", "fdm"});
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->columns(), 12);
  EXPECT_EQ(tlColumnNames(*all)[9], "dBx");
}

TEST(TollesLawsonTerms, UnknownAndRepeatedTermsAreRefused) {
  auto bad = parseTlTerms({"permanent", "inducd"});
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("'inducd'"), std::string::npos);
  auto twice = parseTlTerms({"induced", "induced5"});
  ASSERT_FALSE(twice.ok());
  EXPECT_NE(twice.error().message.find("'induced5' repeats"), std::string::npos);
  EXPECT_FALSE(parseTlTerms({}).ok());
}

// Analytic row: a field along +x gives cos = (1,0,0) and only the x columns.
TEST(TollesLawsonTerms, RowOfAnAxisAlignedField) {
  TlModel m;
  m.terms.fdm = true;
  m.terms.bias = true;
  TlRow row(m.terms.columns());
  tlRow(Vec3(50000.0, 0.0, 0.0), 50000.0, Vec3(10.0, -20.0, 5.0), m, row);
  EXPECT_DOUBLE_EQ(row[0], 1.0);
  EXPECT_DOUBLE_EQ(row[1], 0.0);
  EXPECT_DOUBLE_EQ(row[3], 1.0);  // ĉx·Bx / Bt_scale
  EXPECT_DOUBLE_EQ(row[4], 0.0);
  EXPECT_DOUBLE_EQ(row[9], 10.0 / 50000.0);    // ĉx·Ḃx / Bt_scale
  EXPECT_DOUBLE_EQ(row[10], -20.0 / 50000.0);  // ĉx·Ḃy
  EXPECT_DOUBLE_EQ(row[12], 0.0);              // ĉy·Ḃx
  EXPECT_DOUBLE_EQ(row[18], 10.0);             // Ḃx
  EXPECT_DOUBLE_EQ(row[21], 1.0);              // bias
}

TEST(TollesLawsonTerms, DifferencesMatchMagnavFdm) {
  VecX x(5);
  x << 1.0, 4.0, 9.0, 16.0, 25.0;
  const VecX c = tlDifference(x, TlDerivative::kCentral);
  EXPECT_DOUBLE_EQ(c[0], 3.0);
  EXPECT_DOUBLE_EQ(c[2], 6.0);
  EXPECT_DOUBLE_EQ(c[4], 9.0);
  const VecX b = tlDifference(x, TlDerivative::kBackward);
  EXPECT_DOUBLE_EQ(b[0], 3.0);
  EXPECT_DOUBLE_EQ(b[2], 5.0);
  EXPECT_DOUBLE_EQ(b[4], 9.0);
}

TEST(TollesLawsonSolve, RidgeEqualsTheNormalEquations) {
  MatX A = MatX::Random(200, 6);
  A.col(5) = A.col(4) + 1e-6 * MatX::Random(200, 1);  // nearly collinear
  const VecX y = VecX::Random(200);
  const double lambda = 0.1;
  const VecX c = ridgeSolve(A, y, lambda);
  const MatX N = A.transpose() * A + lambda * MatX::Identity(6, 6);
  const VecX r = N * c - A.transpose() * y;
  EXPECT_LT(r.norm(), 1e-10 * (A.transpose() * y).norm());
  // λ = 0 on a well-posed problem is plain least squares.
  const MatX B = MatX::Random(100, 3);
  const VecX truth(Eigen::Vector3d(1.0, -2.0, 3.0));
  EXPECT_LT((ridgeSolve(B, B * truth, 0.0) - truth).norm(), 1e-12);
}

TEST(TollesLawsonSolve, ConditionNumberOfAScaledIdentity) {
  MatX A = MatX::Zero(10, 3);
  A(0, 0) = 4.0;
  A(1, 1) = 2.0;
  A(2, 2) = 0.5;
  EXPECT_NEAR(conditionNumber(A), 8.0, 1e-12);
}

TEST(TollesLawsonSolve, DetrendRemovesALine) {
  VecX y(50);
  for (Eigen::Index i = 0; i < 50; ++i)
    y[i] = 3.0 + 0.5 * static_cast<double>(i) + std::sin(0.7 * static_cast<double>(i));
  const VecX d = detrend(y);
  VecX expect(50);
  for (Eigen::Index i = 0; i < 50; ++i) expect[i] = std::sin(0.7 * static_cast<double>(i));
  // The residual of sin on [1, i] is sin minus its own small linear fit.
  EXPECT_LT((d - detrend(expect)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(detrend(y, true).mean(), 0.0, 1e-12);
}

// ---------------------------------------------------------------------------
// Conformance: MagNav.jl tl.h5 (tests/data/PROVENANCE.md)

TEST(TollesLawsonConformance, DesignMatrixEqualsMagnav) {
  MAGVIS_TEST_DATA(path, "magnavjl/tl.h5");
  const TlData d = loadTl(path);
  const MatX A = tlDesignMatrix(d.x, d.y, d.z, VecX(), TlModel{});
  ASSERT_EQ(A.rows(), 1000);
  const double err = (A - d.A).cwiseAbs().maxCoeff();
  std::printf("A vs A_a: max abs error %.3g\n", err);
  EXPECT_LT(err, 1e-12);
}

TEST(TollesLawsonConformance, RidgeOnStoredFilteredArraysEqualsMagnav) {
  MAGVIS_TEST_DATA(path, "magnavjl/tl.h5");
  const TlData d = loadTl(path);
  const VecX c = ridgeSolve(d.A_f_t, d.uc_f_t, 1e-3);
  const double rel = (c - d.coef).norm() / d.coef.norm();
  std::printf("ridge vs TL_a_1: relative error %.3g\n", rel);
  EXPECT_LT(rel, 1e-10);
}

TEST(TollesLawsonConformance, DetrendEqualsMagnav) {
  MAGVIS_TEST_DATA(path, "magnavjl/tl.h5");
  const TlData d = loadTl(path);
  const double err = (detrend(d.comp) - d.comp_d).cwiseAbs().maxCoeff();
  std::printf("detrend vs mag_1_comp_d: max abs error %.3g nT\n", err);
  EXPECT_LT(err, 1e-9);
  // mag_1_comp is the aircraft field A·a with the stored coefficients, and
  // mag_1_c = mag_1_uc − mag_1_comp.
  EXPECT_LT((d.uc - d.comp - d.c).cwiseAbs().maxCoeff(), 1e-8);
  // ... without removing its mean.
  EXPECT_LT((d.A * d.coef - d.comp).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(TollesLawsonConformance, FullPipelineMatchesMagnavCompensation) {
  MAGVIS_TEST_DATA(path, "magnavjl/tl.h5");
  const TlData d = loadTl(path);
  TlFitOptions o;
  o.lambda = 1e-3;
  o.trim = 20;
  o.band = BandOptions{0.1, 0.9, 10.0, 4};
  auto fit = fitTollesLawson(d.x, d.y, d.z, d.uc, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const VecX comp = tlAircraftField(d.x, d.y, d.z, d.uc, o.model, false, fit->coef);
  const VecX c = d.uc - comp;
  const VecX c_d = d.uc - detrend(comp);
  const double s = sampleStd(c - d.c), s_d = sampleStd(c_d - d.c_d);
  std::printf("full pipeline: std(mag_1_c - ref) %.4f nT, std(mag_1_c_d - ref) %.4f nT, cond %.3g, "
              "improvement %.2f\n",
              s, s_d, fit->condition_number, fit->improvement_ratio);
  EXPECT_LT(s, 0.1);
  EXPECT_LT(s_d, 0.1);
}

}  // namespace magvis::mag

// ---------------------------------------------------------------------------
// Acceptance on seeded synthetic calibration data

namespace magvis::mag {

namespace {

struct Box {
  sim::CalibrationFlight cal, val;
};

Box boxes() {
  const MainField field = MainField::dipoleFallback();
  const TlModel model;
  const VecX truth = sim::exampleTlCoefficients();
  sim::CalibrationBoxOptions o;  // 3 km, four headings, ±5° pitch, ±10° roll, ±5° yaw
  o.seed = 11;
  Box b;
  b.cal = sim::simulateCalibrationFlight(o, field, model, truth);
  // Validation: another box, other headings, other manoeuvre period, other noise.
  sim::CalibrationBoxOptions v = o;
  v.heading0_deg = 45.0;
  v.manoeuvre_period_s = 5.0;
  v.lat_deg = 45.3;
  v.seed = 12;
  b.val = sim::simulateCalibrationFlight(v, field, model, truth);
  return b;
}

}  // namespace

// GIVEN a calibration box with a known aircraft field of several hundred nT,
// fluxgate noise 1 nT and scalar noise 0.05 nT
// WHEN the 18 coefficients are fitted (0.1–0.9 Hz, default λ)
// THEN the fitted model recovers the aircraft field on a separate validation
// box to ≤ 1 nT RMS, and the improvement ratio is ≥ 20.
// The RMS is taken about the mean error: a constant offset lies in the two
// structural null directions (tlStructuralNullDirections), cannot be told from
// a scalar-magnetometer or map bias by any calibration, and is absorbed by the
// filter's magnetic bias state. The offset is printed.
TEST(TollesLawsonAcceptance, CalibrationBoxRecoversTheAircraftField) {
  const Box b = boxes();
  const double span = b.cal.aircraft_nT.maxCoeff() - b.cal.aircraft_nT.minCoeff();
  const double level = b.cal.aircraft_nT.cwiseAbs().maxCoeff();
  std::printf("true aircraft field: up to %.1f nT, peak-to-peak %.1f nT over %zu samples\n", level, span, b.cal.size());
  ASSERT_GT(level, 200.0);

  TlFitOptions o;
  o.band.fs_Hz = 10.0;
  auto fit = fitTollesLawson(b.cal.flux_x_nT, b.cal.flux_y_nT, b.cal.flux_z_nT, b.cal.scalar_nT, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const VecX est = tlAircraftField(b.val.flux_x_nT, b.val.flux_y_nT, b.val.flux_z_nT, b.val.scalar_nT, o.model, false,
                                   fit->coef);
  const VecX err = est - b.val.aircraft_nT;
  const double rms = std::sqrt(detrend(err, true).squaredNorm() / static_cast<double>(err.size()));
  std::printf("fit: cond %.3g (excitable terms %.3g), residual std %.4f nT, std before %.3f nT, after %.4f nT, "
              "improvement %.1f\n",
              fit->condition_number, fit->condition_number_excited, fit->residual_std_nT, fit->std_before_nT,
              fit->std_after_nT, fit->improvement_ratio);
  std::printf("validation box: aircraft field error RMS %.4f nT about a constant offset of %.2f nT\n", rms, err.mean());
  EXPECT_LE(rms, 1.0);
  EXPECT_GE(fit->improvement_ratio, 20.0);
  // The figures agree with each other: after = residual (the filter is linear).
  EXPECT_NEAR(fit->std_after_nT, fit->residual_std_nT, 1e-3 * fit->residual_std_nT);
  EXPECT_EQ(fit->samples_fitted, fit->samples - 40);
  EXPECT_TRUE(fit->warnings.empty()) << fit->warnings.front();
}

// The strong ridge of MagNav.jl's real-data examples (λ = 0.025) biases the fit
// on this box: the default λ is not there by accident.
TEST(TollesLawsonAcceptance, StrongRidgeBiasesTheFit) {
  const Box b = boxes();
  TlFitOptions o;
  o.lambda = 0.025;
  auto fit = fitTollesLawson(b.cal.flux_x_nT, b.cal.flux_y_nT, b.cal.flux_z_nT, b.cal.scalar_nT, o);
  ASSERT_TRUE(fit.ok());
  const VecX err = tlAircraftField(b.val.flux_x_nT, b.val.flux_y_nT, b.val.flux_z_nT, b.val.scalar_nT, o.model, false,
                                   fit->coef) -
                   b.val.aircraft_nT;
  const double rms = std::sqrt(detrend(err, true).squaredNorm() / static_cast<double>(err.size()));
  std::printf("lambda 0.025: validation RMS %.3f nT, improvement %.1f\n", rms, fit->improvement_ratio);
  EXPECT_GT(rms, 2.0);
}

// Without compensation the validation box carries the full aircraft field: the
// test above is not passing because the field is small.
TEST(TollesLawsonAcceptance, UncompensatedErrorIsLarge) {
  const Box b = boxes();
  const double rms = std::sqrt(b.val.aircraft_nT.squaredNorm() / static_cast<double>(b.val.size()));
  EXPECT_GT(rms, 100.0);
}

TEST(TollesLawsonFit, BadSegmentsAreRefusedWithTheReason) {
  const Box b = boxes();
  const sim::CalibrationFlight& c = b.cal;
  TlFitOptions o;
  auto expectError = [&](const VecX& x, const VecX& y, const VecX& z, const VecX& s, const std::string& what) {
    auto r = fitTollesLawson(x, y, z, s, o);
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  };
  // Mismatched lengths.
  expectError(c.flux_x_nT.head(500), c.flux_y_nT, c.flux_z_nT, c.scalar_nT, "mismatched lengths: flux x 500");
  // A NaN, named by signal and index.
  VecX s = c.scalar_nT;
  s[123] = std::nan("");
  expectError(c.flux_x_nT, c.flux_y_nT, c.flux_z_nT, s, "scalar sample 123 is nan");
  // Too short: 18 terms and trim 20 need 220 samples.
  expectError(c.flux_x_nT.head(150), c.flux_y_nT.head(150), c.flux_z_nT.head(150), c.scalar_nT.head(150),
              "has 150 samples; 18 terms with trim 20 need at least 220");
  // Straight and level: no manoeuvres (the first 10 s of a leg, repeated).
  const Eigen::Index n = 600;
  VecX x(n), y(n), z(n), t(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    x[i] = c.flux_x_nT[0] + c.flux_x_nT[i % 50] - c.true_x_nT[i % 50];  // noise only
    y[i] = c.flux_y_nT[0] + c.flux_y_nT[i % 50] - c.true_y_nT[i % 50];
    z[i] = c.flux_z_nT[0] + c.flux_z_nT[i % 50] - c.true_z_nT[i % 50];
    t[i] = c.scalar_nT[0];
  }
  expectError(x, y, z, t, "no manoeuvres");
}

// Modified Tolles-Lawson (Bt from the scalar magnetometer) and other term
// sets fit the box as well; without a filter nothing is trimmed.
TEST(TollesLawsonFit, ModifiedModelReducedTermsAndNoFilter) {
  const Box b = boxes();
  const sim::CalibrationFlight& c = b.cal;
  TlFitOptions o;
  o.use_scalar_as_bt = true;
  auto fit = fitTollesLawson(c.flux_x_nT, c.flux_y_nT, c.flux_z_nT, c.scalar_nT, o);
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  const VecX err = tlAircraftField(b.val.flux_x_nT, b.val.flux_y_nT, b.val.flux_z_nT, b.val.scalar_nT, o.model, true,
                                   fit->coef) -
                   b.val.aircraft_nT;
  const double rms = std::sqrt(detrend(err, true).squaredNorm() / static_cast<double>(err.size()));
  std::printf("modified TL: improvement %.1f, validation RMS %.4f nT\n", fit->improvement_ratio, rms);
  EXPECT_LE(rms, 1.0);
  EXPECT_GE(fit->improvement_ratio, 20.0);

  // induced5 + eddy8 has no structural null direction: both condition numbers agree.
  TlFitOptions r;
  r.model.terms = TlTerms{true, 5, 8, false, false};
  auto reduced = fitTollesLawson(c.flux_x_nT, c.flux_y_nT, c.flux_z_nT, c.scalar_nT, r);
  ASSERT_TRUE(reduced.ok());
  EXPECT_EQ(reduced->coef.size(), 16);
  EXPECT_DOUBLE_EQ(reduced->condition_number, reduced->condition_number_excited);

  TlFitOptions none;
  none.band = BandOptions{-1.0, -1.0, 10.0, 4};
  auto all_pass = fitTollesLawson(c.flux_x_nT, c.flux_y_nT, c.flux_z_nT, c.scalar_nT, none);
  ASSERT_TRUE(all_pass.ok()) << all_pass.error().message;
  EXPECT_EQ(all_pass->band_type, BandType::kAllPass);
  EXPECT_EQ(all_pass->samples_fitted, all_pass->samples);
}

TEST(TlCompensator, ModifiedModelStreamEqualsBatch) {
  const Box b = boxes();
  const sim::CalibrationFlight& v = b.val;
  const TlModel model;
  const VecX coef = sim::exampleTlCoefficients();
  const VecX batch = tlAircraftField(v.flux_x_nT, v.flux_y_nT, v.flux_z_nT, v.scalar_nT, model, true, coef);
  auto comp = TlCompensator::create(model, coef, Time::fromSeconds(0.1), true);
  ASSERT_TRUE(comp.ok());
  double worst = 0.0;
  Eigen::Index k = 0;
  for (Eigen::Index i = 0; i < v.t_s.size(); ++i)
    if (auto o = comp->push(Time::fromSeconds(v.t_s[i]), Vec3(v.flux_x_nT[i], v.flux_y_nT[i], v.flux_z_nT[i]),
                            v.scalar_nT[i]))
      worst = std::max(worst, std::abs(o->aircraft_nT - batch[k++]));
  if (auto o = comp->flush()) worst = std::max(worst, std::abs(o->aircraft_nT - batch[k++]));
  EXPECT_EQ(k, batch.size());
  EXPECT_LE(worst, 1e-9);
}

// One heading, pitch only: the yaw- and roll-driven terms are not excited.
TEST(TollesLawsonFit, OneLegOfPitchOnlyWarnsAboutTheCondition) {
  const MainField field = MainField::dipoleFallback();
  sim::CalibrationBoxOptions o;
  o.roll_amp_deg = 0.0;
  o.yaw_amp_deg = 0.0;
  o.cycles = 10;
  const auto c = sim::simulateCalibrationFlight(o, field, TlModel{}, sim::exampleTlCoefficients());
  const Eigen::Index n = 700;  // straight, then 60 s of pitch on the first leg
  auto fit = fitTollesLawson(c.flux_x_nT.head(n), c.flux_y_nT.head(n), c.flux_z_nT.head(n), c.scalar_nT.head(n),
                             TlFitOptions{});
  ASSERT_TRUE(fit.ok()) << fit.error().message;
  std::printf("one pitch-only leg: condition number %.3g (excitable terms %.3g)\n", fit->condition_number,
              fit->condition_number_excited);
  ASSERT_EQ(fit->warnings.size(), 1u);
  EXPECT_NE(fit->warnings[0].find("did not excite every term"), std::string::npos);
  // The whole box, pitch only: the turns and headings excite enough.
  auto box = fitTollesLawson(c.flux_x_nT, c.flux_y_nT, c.flux_z_nT, c.scalar_nT, TlFitOptions{});
  ASSERT_TRUE(box.ok());
  EXPECT_LT(box->condition_number_excited, 1e4);
}

// ---------------------------------------------------------------------------
// Streaming compensation

namespace {

void expectStreamEqualsBatch(TlDerivative scheme) {
  const Box b = boxes();
  const sim::CalibrationFlight& v = b.val;
  TlModel model;
  model.derivative = scheme;
  const VecX coef = sim::exampleTlCoefficients();
  const VecX batch = tlAircraftField(v.flux_x_nT, v.flux_y_nT, v.flux_z_nT, v.scalar_nT, model, false, coef);
  auto comp = TlCompensator::create(model, coef, Time::fromSeconds(0.1), false);
  ASSERT_TRUE(comp.ok()) << comp.error().message;
  std::vector<TlOutput> out;
  for (Eigen::Index i = 0; i < v.t_s.size(); ++i) {
    const Time t = Time::fromSeconds(v.t_s[i]);
    if (auto o = comp->push(t, Vec3(v.flux_x_nT[i], v.flux_y_nT[i], v.flux_z_nT[i]), v.scalar_nT[i])) out.push_back(*o);
    // Latency: central gives sample i−1 on arrival of i, backward gives i.
    if (i > 0) {
      ASSERT_FALSE(out.empty());
      EXPECT_EQ(out.back().t, Time::fromSeconds(v.t_s[scheme == TlDerivative::kCentral ? i - 1 : i]));
    }
  }
  if (auto o = comp->flush()) out.push_back(*o);
  ASSERT_EQ(static_cast<Eigen::Index>(out.size()), batch.size());
  double worst = 0.0;
  for (std::size_t i = 1; i < out.size(); ++i) {
    worst = std::max(worst, std::abs(out[i].aircraft_nT - batch[static_cast<Eigen::Index>(i)]));
    EXPECT_DOUBLE_EQ(out[i].compensated_nT, v.scalar_nT[static_cast<Eigen::Index>(i)] - out[i].aircraft_nT);
  }
  std::printf("%s: streaming vs batch, worst difference after the first sample %.3g nT\n", toString(scheme), worst);
  EXPECT_LE(worst, 1e-9);
  if (scheme == TlDerivative::kCentral) {
    EXPECT_LE(std::abs(out[0].aircraft_nT - batch[0]), 1e-9);
  }
  EXPECT_EQ(comp->latency(), scheme == TlDerivative::kCentral ? Time::fromSeconds(0.1) : Time{});
}

}  // namespace

TEST(TlCompensator, CentralStreamEqualsBatch) { expectStreamEqualsBatch(TlDerivative::kCentral); }
TEST(TlCompensator, BackwardStreamEqualsBatch) { expectStreamEqualsBatch(TlDerivative::kBackward); }

// A gap or a NaN splits the record: each piece then equals the batch
// compensation of that piece alone; the bad sample is counted, not output.
TEST(TlCompensator, GapsAndBadSamplesRestartTheDifferenceChain) {
  const Box b = boxes();
  const sim::CalibrationFlight& v = b.val;
  const TlModel model;
  const VecX coef = sim::exampleTlCoefficients();
  auto comp = TlCompensator::create(model, coef, Time::fromSeconds(0.1), false);
  ASSERT_TRUE(comp.ok());
  const Eigen::Index n = 400, bad = 150, gap_from = 300;  // samples 300.. shifted by 0.5 s
  std::vector<TlOutput> out;
  for (Eigen::Index i = 0; i < n; ++i) {
    Vec3 f(v.flux_x_nT[i], v.flux_y_nT[i], v.flux_z_nT[i]);
    if (i == bad) f.y() = std::numeric_limits<double>::infinity();
    const Time t = Time::fromSeconds(v.t_s[i] + (i >= gap_from ? 0.5 : 0.0));
    if (auto o = comp->push(t, f, v.scalar_nT[i])) out.push_back(*o);
  }
  // A repeated time stamp is refused.
  EXPECT_FALSE(comp->push(out.back().t, Vec3(1.0, 2.0, 3.0), 5.0).has_value());
  if (auto o = comp->flush()) out.push_back(*o);
  EXPECT_EQ(comp->rejectedNonFinite(), 1u);
  EXPECT_EQ(comp->rejectedTimeReversal(), 1u);
  EXPECT_EQ(comp->restarts(), 1u);
  ASSERT_EQ(static_cast<Eigen::Index>(out.size()), n - 1);
  // Piece by piece against the batch.
  auto piece = [&](Eigen::Index from, Eigen::Index to) {
    return tlAircraftField(v.flux_x_nT.segment(from, to - from), v.flux_y_nT.segment(from, to - from),
                           v.flux_z_nT.segment(from, to - from), v.scalar_nT.segment(from, to - from), model, false,
                           coef);
  };
  const VecX p1 = piece(0, bad), p2 = piece(bad + 1, gap_from), p3 = piece(gap_from, n);
  double worst = 0.0;
  for (Eigen::Index i = 0; i < bad; ++i)
    worst = std::max(worst, std::abs(out[static_cast<std::size_t>(i)].aircraft_nT - p1[i]));
  for (Eigen::Index i = bad + 1; i < gap_from; ++i)
    worst = std::max(worst, std::abs(out[static_cast<std::size_t>(i - 1)].aircraft_nT - p2[i - bad - 1]));
  for (Eigen::Index i = gap_from; i < n; ++i)
    worst = std::max(worst, std::abs(out[static_cast<std::size_t>(i - 1)].aircraft_nT - p3[i - gap_from]));
  EXPECT_LE(worst, 1e-9);
  EXPECT_TRUE(out[static_cast<std::size_t>(bad)].restarted);           // first sample after the NaN
  EXPECT_TRUE(out[static_cast<std::size_t>(gap_from - 1)].restarted);  // first sample after the gap
  // Central differences are one-sided at a restart, as the batch: every output has its derivative.
  for (const TlOutput& o : out) EXPECT_FALSE(o.derivative_missing);
}

// Backward differences have no previous sample at a start or after a gap: Ḃ
// is taken as 0 there, so with derivative terms the output is flagged (the
// engine does not fuse it); without them it is exact.
TEST(TlCompensator, BackwardRestartsFlagTheMissingDerivative) {
  const Box b = boxes();
  const sim::CalibrationFlight& v = b.val;
  for (const bool eddy : {true, false}) {
    TlModel model;
    model.derivative = TlDerivative::kBackward;
    if (!eddy) model.terms.eddy = 0;
    VecX coef = sim::exampleTlCoefficients();
    if (!eddy) coef = coef.head(model.terms.columns()).eval();
    auto comp = TlCompensator::create(model, coef, Time::fromSeconds(0.1), false);
    ASSERT_TRUE(comp.ok()) << comp.error().message;
    std::vector<TlOutput> out;
    for (Eigen::Index i = 0; i < 100; ++i) {
      const Time t = Time::fromSeconds(v.t_s[i] + (i >= 50 ? 0.5 : 0.0));  // a gap before sample 50
      if (auto o = comp->push(t, Vec3(v.flux_x_nT[i], v.flux_y_nT[i], v.flux_z_nT[i]), v.scalar_nT[i]))
        out.push_back(*o);
    }
    ASSERT_EQ(out.size(), 100u);
    for (std::size_t i = 0; i < out.size(); ++i)
      EXPECT_EQ(out[i].derivative_missing, eddy && (i == 0 || i == 50)) << "sample " << i << " eddy " << eddy;
  }
}

TEST(TlCompensator, NoHeapAllocationPerSample) {
  const Box b = boxes();
  const sim::CalibrationFlight& v = b.val;
  for (TlDerivative scheme : {TlDerivative::kCentral, TlDerivative::kBackward}) {
    TlModel model;
    model.derivative = scheme;
    auto comp = TlCompensator::create(model, sim::exampleTlCoefficients(), Time::fromSeconds(0.1), false);
    ASSERT_TRUE(comp.ok());
    double sink = 0.0;
    const std::size_t before = magvis::test::g_allocations;
    for (Eigen::Index i = 0; i < v.t_s.size(); ++i) {
      // Includes a gap and a bad sample: the restart paths allocate nothing either.
      const double t = v.t_s[i] + (i > 1000 ? 1.0 : 0.0);
      const double s = i == 2000 ? std::nan("") : v.scalar_nT[i];
      if (auto o = comp->push(Time::fromSeconds(t), Vec3(v.flux_x_nT[i], v.flux_y_nT[i], v.flux_z_nT[i]), s))
        sink += o->compensated_nT;
    }
    if (auto o = comp->flush()) sink += o->compensated_nT;
    EXPECT_EQ(magvis::test::g_allocations - before, 0u) << toString(scheme);
    EXPECT_TRUE(std::isfinite(sink));
  }
  // The hook sees Eigen's allocations (so the zero above means something).
  const std::size_t before = magvis::test::g_allocations;
  const VecX probe = VecX::Constant(1000, 1.0);
  asm volatile("" : : "g"(probe.data()) : "memory");  // keep the allocation
  EXPECT_GE(magvis::test::g_allocations - before, 1u);
  EXPECT_EQ(probe.sum(), 1000.0);
}

TEST(TlCompensator, RefusesAWrongCoefficientCount) {
  auto c = TlCompensator::create(TlModel{}, VecX::Zero(17), Time::fromSeconds(0.1), false);
  ASSERT_FALSE(c.ok());
  EXPECT_NE(c.error().message.find("17 coefficients for 18 columns"), std::string::npos);
}

}  // namespace magvis::mag
