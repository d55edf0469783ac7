#include "magvis/mag/tolles_lawson.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace magvis::mag {

namespace {

std::string num(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

int TlTerms::columns() const { return (permanent ? 3 : 0) + induced + eddy + (fdm ? 3 : 0) + (bias ? 1 : 0); }

bool TlTerms::operator==(const TlTerms& o) const {
  return permanent == o.permanent && induced == o.induced && eddy == o.eddy && fdm == o.fdm && bias == o.bias;
}

Result<TlTerms> parseTlTerms(const std::vector<std::string>& names) {
  TlTerms t{false, 0, 0, false, false};
  bool seen_perm = false, seen_ind = false, seen_eddy = false, seen_fdm = false, seen_bias = false;
  auto once = [](bool& seen, const std::string& name) -> Result<void> {
    if (seen) return Error{"Tolles-Lawson terms: '" + name + "' repeats a term group already given"};
    seen = true;
    return {};
  };
  for (const std::string& n : names) {
    Result<void> r;
    if (n == "permanent" || n == "p" || n == "permanent3" || n == "p3") {
      r = once(seen_perm, n);
      t.permanent = true;
    } else if (n == "induced" || n == "i" || n == "induced6" || n == "i6") {
      r = once(seen_ind, n);
      t.induced = 6;
    } else if (n == "induced5" || n == "i5") {
      r = once(seen_ind, n);
      t.induced = 5;
    } else if (n == "induced3" || n == "i3") {
      r = once(seen_ind, n);
      t.induced = 3;
    } else if (n == "eddy" || n == "e" || n == "eddy9" || n == "e9") {
      r = once(seen_eddy, n);
      t.eddy = 9;
    } else if (n == "eddy8" || n == "e8") {
      r = once(seen_eddy, n);
      t.eddy = 8;
    } else if (n == "eddy3" || n == "e3") {
      r = once(seen_eddy, n);
      t.eddy = 3;
    } else if (n == "fdm" || n == "f" || n == "d" || n == "fdm3" || n == "f3" || n == "d3") {
      r = once(seen_fdm, n);
      t.fdm = true;
    } else if (n == "bias" || n == "b") {
      r = once(seen_bias, n);
      t.bias = true;
    } else {
      return Error{"Tolles-Lawson terms: unknown term '" + n +
                   "' (known: permanent, induced, induced5, induced3, eddy, eddy8, eddy3, fdm, bias)"};
    }
    if (!r) return r.error();
  }
  if (t.columns() == 0) return Error{"Tolles-Lawson terms: no term selected"};
  return t;
}

std::vector<std::string> tlTermNames(const TlTerms& t) {
  std::vector<std::string> n;
  if (t.permanent) n.emplace_back("permanent");
  if (t.induced == 6) n.emplace_back("induced");
  if (t.induced == 5) n.emplace_back("induced5");
  if (t.induced == 3) n.emplace_back("induced3");
  if (t.eddy == 9) n.emplace_back("eddy");
  if (t.eddy == 8) n.emplace_back("eddy8");
  if (t.eddy == 3) n.emplace_back("eddy3");
  if (t.fdm) n.emplace_back("fdm");
  if (t.bias) n.emplace_back("bias");
  return n;
}

std::vector<std::string> tlColumnNames(const TlTerms& t) {
  std::vector<std::string> n;
  if (t.permanent) n.insert(n.end(), {"Bx_hat", "By_hat", "Bz_hat"});
  if (t.induced == 6 || t.induced == 5) {
    n.insert(n.end(), {"Bx_hat*Bx", "Bx_hat*By", "Bx_hat*Bz", "By_hat*By", "By_hat*Bz"});
    if (t.induced == 6) n.emplace_back("Bz_hat*Bz");
  } else if (t.induced == 3) {
    n.insert(n.end(), {"Bx_hat*Bx", "By_hat*By", "Bz_hat*Bz"});
  }
  if (t.eddy == 9 || t.eddy == 8) {
    n.insert(n.end(), {"Bx_hat*dBx", "Bx_hat*dBy", "Bx_hat*dBz", "By_hat*dBx", "By_hat*dBy", "By_hat*dBz", "Bz_hat*dBx",
                       "Bz_hat*dBy"});
    if (t.eddy == 9) n.emplace_back("Bz_hat*dBz");
  } else if (t.eddy == 3) {
    n.insert(n.end(), {"Bx_hat*dBx", "By_hat*dBy", "Bz_hat*dBz"});
  }
  if (t.fdm) n.insert(n.end(), {"dBx", "dBy", "dBz"});
  if (t.bias) n.emplace_back("bias");
  return n;
}

const char* toString(TlDerivative d) { return d == TlDerivative::kCentral ? "central" : "backward"; }

Result<TlDerivative> parseTlDerivative(const std::string& name) {
  if (name == "central") return TlDerivative::kCentral;
  if (name == "backward") return TlDerivative::kBackward;
  return Error{"Tolles-Lawson derivative: unknown scheme '" + name + "' (central or backward)"};
}

// Same arithmetic order as MagNav.jl create_TL_A: ĉ = B/Bt, then (ĉi·Bj)/Bt_scale.
void tlRow(const Vec3& b, double bt, const Vec3& b_dot, const TlModel& model, TlRow& row) {
  const TlTerms& t = model.terms;
  const double s = model.bt_scale_nT;
  const double cx = b.x() / bt, cy = b.y() / bt, cz = b.z() / bt;
  Eigen::Index k = 0;
  if (t.permanent) {
    row[k++] = cx;
    row[k++] = cy;
    row[k++] = cz;
  }
  if (t.induced == 6 || t.induced == 5) {
    row[k++] = cx * b.x() / s;
    row[k++] = cx * b.y() / s;
    row[k++] = cx * b.z() / s;
    row[k++] = cy * b.y() / s;
    row[k++] = cy * b.z() / s;
    if (t.induced == 6) row[k++] = cz * b.z() / s;
  } else if (t.induced == 3) {
    row[k++] = cx * b.x() / s;
    row[k++] = cy * b.y() / s;
    row[k++] = cz * b.z() / s;
  }
  if (t.eddy == 9 || t.eddy == 8) {
    row[k++] = cx * b_dot.x() / s;
    row[k++] = cx * b_dot.y() / s;
    row[k++] = cx * b_dot.z() / s;
    row[k++] = cy * b_dot.x() / s;
    row[k++] = cy * b_dot.y() / s;
    row[k++] = cy * b_dot.z() / s;
    row[k++] = cz * b_dot.x() / s;
    row[k++] = cz * b_dot.y() / s;
    if (t.eddy == 9) row[k++] = cz * b_dot.z() / s;
  } else if (t.eddy == 3) {
    row[k++] = cx * b_dot.x() / s;
    row[k++] = cy * b_dot.y() / s;
    row[k++] = cz * b_dot.z() / s;
  }
  if (t.fdm) {
    row[k++] = b_dot.x();
    row[k++] = b_dot.y();
    row[k++] = b_dot.z();
  }
  if (t.bias) row[k++] = 1.0;
}

VecX tlDifference(const VecX& x, TlDerivative scheme) {
  const Eigen::Index n = x.size();
  VecX d = VecX::Zero(n);
  if (n < 2) return d;
  d[0] = x[1] - x[0];
  d[n - 1] = x[n - 1] - x[n - 2];
  for (Eigen::Index i = 1; i + 1 < n; ++i)
    d[i] = scheme == TlDerivative::kCentral ? (x[i + 1] - x[i - 1]) / 2 : x[i] - x[i - 1];
  return d;
}

MatX tlDesignMatrix(const VecX& bx, const VecX& by, const VecX& bz, const VecX& bt, const TlModel& model) {
  const Eigen::Index n = bx.size();
  const VecX dx = tlDifference(bx, model.derivative);
  const VecX dy = tlDifference(by, model.derivative);
  const VecX dz = tlDifference(bz, model.derivative);
  const int m = model.terms.columns();
  MatX A(n, m);
  TlRow row(m);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 b(bx[i], by[i], bz[i]);
    const double t = bt.size() == 0 ? std::sqrt(bx[i] * bx[i] + by[i] * by[i] + bz[i] * bz[i]) : bt[i];
    tlRow(b, t, Vec3(dx[i], dy[i], dz[i]), model, row);
    A.row(i) = row.transpose();
  }
  return A;
}

VecX ridgeSolve(const MatX& A, const VecX& y, double lambda, VecX* singular_values) {
  // Thin QR of A (one pass over the n×m data), then the small ridge problem
  //   min |Qᵀy − R c|² + λ|c|²  =  min |[R; √λ I] c − [Qᵀy; 0]|²
  // by a column-pivoted QR of the 2m×m stack.
  const Eigen::Index n = A.rows(), m = A.cols();
  const Eigen::HouseholderQR<MatX> qr(A);
  const Eigen::Index k = std::min(n, m);
  MatX S = MatX::Zero(k + m, m);
  S.topRows(k) = qr.matrixQR().topRows(k).triangularView<Eigen::Upper>();
  S.bottomRows(m) = std::sqrt(std::max(lambda, 0.0)) * MatX::Identity(m, m);
  const VecX qty = qr.householderQ().adjoint() * y;
  VecX z = VecX::Zero(k + m);
  z.head(k) = qty.head(k);
  if (singular_values) *singular_values = Eigen::JacobiSVD<MatX>(S.topRows(k)).singularValues();
  return S.colPivHouseholderQr().solve(z);
}

VecX singularValues(const MatX& A) {
  // The singular values of A are those of the R factor of its QR (cheap for n ≫ m).
  const Eigen::HouseholderQR<MatX> qr(A);
  const Eigen::Index m = A.cols();
  const MatX R = qr.matrixQR().topRows(std::min(A.rows(), m)).triangularView<Eigen::Upper>();
  return Eigen::JacobiSVD<MatX>(R).singularValues();
}

namespace {
double ratio(const VecX& s, Eigen::Index last) {
  if (s.size() == 0 || last < 0 || !(s[last] > 0.0)) return std::numeric_limits<double>::infinity();
  return s[0] / s[last];
}
}  // namespace

double conditionNumber(const MatX& A) {
  const VecX s = singularValues(A);
  return ratio(s, s.size() - 1);
}

int tlStructuralNullDirections(const TlTerms& t) {
  return (t.induced == 6 || t.induced == 3 ? 1 : 0) + (t.eddy == 9 || t.eddy == 3 ? 1 : 0);
}

VecX detrend(const VecX& y, bool mean_only) {
  if (mean_only) return (y.array() - y.mean()).matrix();
  const Eigen::Index n = y.size();
  MatX X(n, 2);
  for (Eigen::Index i = 0; i < n; ++i) {
    X(i, 0) = 1.0;
    X(i, 1) = static_cast<double>(i + 1);
  }
  const VecX c = X.colPivHouseholderQr().solve(y);
  return y - X * c;
}

double sampleStd(const VecX& x) {
  if (x.size() < 2) return 0.0;
  const double m = x.mean();
  return std::sqrt((x.array() - m).square().sum() / static_cast<double>(x.size() - 1));
}

namespace {

Result<void> checkFinite(const VecX& v, const char* what) {
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      return Error{std::string("Tolles-Lawson fit: ") + what + " sample " + std::to_string(i) + " is " + num(v[i]) +
                   "; the segment must hold finite samples only"};
  return {};
}

}  // namespace

Result<TlFit> fitTollesLawson(const VecX& bx, const VecX& by, const VecX& bz, const VecX& scalar,
                              const TlFitOptions& o) {
  const Eigen::Index n = scalar.size();
  if (bx.size() != n || by.size() != n || bz.size() != n)
    return Error{"Tolles-Lawson fit: mismatched lengths: flux x " + std::to_string(bx.size()) + ", y " +
                 std::to_string(by.size()) + ", z " + std::to_string(bz.size()) + ", scalar " + std::to_string(n)};
  for (auto [v, what] :
       {std::pair<const VecX*, const char*>{&bx, "flux x"}, {&by, "flux y"}, {&bz, "flux z"}, {&scalar, "scalar"}}) {
    auto r = checkFinite(*v, what);
    if (!r) return r.error();
  }
  if (o.trim < 0) return Error{"Tolles-Lawson fit: trim " + std::to_string(o.trim) + " must be >= 0"};
  if (!(o.lambda >= 0.0) || !std::isfinite(o.lambda))
    return Error{"Tolles-Lawson fit: lambda " + num(o.lambda) + " must be finite and >= 0"};
  if (!(o.model.bt_scale_nT > 0.0))
    return Error{"Tolles-Lawson fit: Bt_scale " + num(o.model.bt_scale_nT) + " nT must be > 0"};
  const int m = o.model.terms.columns();
  if (m == 0) return Error{"Tolles-Lawson fit: no term selected"};
  auto filter = ButterworthFilter::design(o.band);
  if (!filter) return Error{"Tolles-Lawson fit: " + filter.error().message};
  const bool filtering = filter->type() != BandType::kAllPass;
  const Eigen::Index trim = filtering ? o.trim : 0;
  const Eigen::Index need = std::max<Eigen::Index>(2 * trim + 10 * m,
                                                   static_cast<Eigen::Index>(filter->padLength()) + 1);
  if (n < need)
    return Error{"Tolles-Lawson fit: the segment has " + std::to_string(n) + " samples; " + std::to_string(m) +
                 " terms with trim " + std::to_string(trim) + " need at least " + std::to_string(need) + " (" +
                 num(static_cast<double>(need) / o.band.fs_Hz) + " s at " + num(o.band.fs_Hz) + " Hz)"};
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = o.use_scalar_as_bt ? scalar[i] : std::sqrt(bx[i] * bx[i] + by[i] * by[i] + bz[i] * bz[i]);
    if (!(t > 0.0))
      return Error{"Tolles-Lawson fit: total field at sample " + std::to_string(i) + " is " + num(t) +
                   " nT; direction cosines need a positive total field"};
  }

  const VecX bt = o.use_scalar_as_bt ? scalar : VecX();
  const MatX A = tlDesignMatrix(bx, by, bz, bt, o.model);
  const Eigen::Index nf = n - 2 * trim;

  auto bandpass = [&](const VecX& v) -> VecX {
    if (!filtering) return v;
    VecX f = filter->filtfilt(v).value();  // length checked above
    return f.segment(trim, nf);
  };
  MatX Af(nf, m);
  for (Eigen::Index j = 0; j < m; ++j) {
    const VecX col = A.col(j);
    // Constant columns (bias) are kept as they are, as MagNav.jl bpf_data does.
    if (sampleStd(col) <= std::numeric_limits<double>::epsilon())
      Af.col(j) = col.segment(trim, nf);
    else
      Af.col(j) = bandpass(col);
  }
  const VecX yf = bandpass(scalar);

  // Manoeuvres: the band-passed direction cosines must move.
  double cos_std = 0.0;
  if (o.model.terms.permanent) {  // the first three columns are the cosines
    for (Eigen::Index j = 0; j < 3; ++j) cos_std = std::max(cos_std, sampleStd(Af.col(j)));
  } else {
    TlModel perm_only;
    perm_only.terms = TlTerms{true, 0, 0, false, false};
    const MatX C = tlDesignMatrix(bx, by, bz, bt, perm_only);
    for (Eigen::Index j = 0; j < 3; ++j) cos_std = std::max(cos_std, sampleStd(bandpass(C.col(j))));
  }
  if (filtering && cos_std < 1e-3)
    return Error{"Tolles-Lawson fit: the segment has no manoeuvres: the band-passed direction cosines "
                 "vary by at most " +
                 num(cos_std) + " (std; at least 1e-3 needed); a calibration needs pitch, roll and yaw manoeuvres"};

  TlFit fit;
  fit.model = o.model;
  fit.band_type = filter->type();
  fit.samples = static_cast<std::size_t>(n);
  fit.samples_fitted = static_cast<std::size_t>(nf);
  VecX sv;
  fit.coef = ridgeSolve(Af, yf, o.lambda, &sv);
  fit.condition_number = ratio(sv, sv.size() - 1);
  fit.condition_number_excited = ratio(sv, sv.size() - 1 - tlStructuralNullDirections(o.model.terms));
  fit.residual_std_nT = sampleStd(yf - Af * fit.coef);
  fit.std_before_nT = sampleStd(yf);
  fit.std_after_nT = sampleStd(bandpass(scalar - A * fit.coef));
  fit.improvement_ratio = fit.std_before_nT / fit.std_after_nT;
  if (!(fit.condition_number_excited <= o.max_condition))
    fit.warnings.push_back("condition number " + num(fit.condition_number_excited) + " (excitable terms) exceeds " +
                           num(o.max_condition) +
                           ": the manoeuvres did not excite every term; the weakly excited "
                           "coefficients are set by the ridge term (lambda " +
                           num(o.lambda) + ")");
  return fit;
}

VecX tlAircraftField(const VecX& bx, const VecX& by, const VecX& bz, const VecX& scalar, const TlModel& model,
                     bool use_scalar_as_bt, const VecX& coef) {
  return tlDesignMatrix(bx, by, bz, use_scalar_as_bt ? scalar : VecX(), model) * coef;
}

// ---------------------------------------------------------------------------
// Streaming compensator

Result<TlCompensator> TlCompensator::create(const TlModel& model, const VecX& coef, Time sample_period,
                                            bool use_scalar_as_bt) {
  if (coef.size() != model.terms.columns())
    return Error{"Tolles-Lawson compensator: " + std::to_string(coef.size()) + " coefficients for " +
                 std::to_string(model.terms.columns()) + " columns"};
  if (!coef.allFinite()) return Error{"Tolles-Lawson compensator: coefficients are not all finite"};
  if (sample_period.nanoseconds() <= 0)
    return Error{"Tolles-Lawson compensator: sample period " + sample_period.toString() + " must be > 0"};
  return TlCompensator(model, coef, sample_period, use_scalar_as_bt);
}

TlCompensator::TlCompensator(const TlModel& model, const VecX& coef, Time period, bool use_scalar_as_bt)
    : model_(model), coef_(coef), row_(coef.size()), period_(period), use_scalar_as_bt_(use_scalar_as_bt) {}

TlOutput TlCompensator::emit(const Held& s, const Vec3& b_dot) {
  const double bt = use_scalar_as_bt_ ? s.scalar : s.b.norm();
  tlRow(s.b, bt, b_dot, model_, row_);
  TlOutput out;
  out.t = s.t;
  out.scalar_nT = s.scalar;
  // Same summation order as a matrix-vector product row·a.
  out.aircraft_nT = row_.dot(coef_);
  out.compensated_nT = s.scalar - out.aircraft_nT;
  out.restarted = s.restarted;
  out.derivative_missing = s.restarted && model_.derivative == TlDerivative::kBackward &&
                           (model_.terms.eddy > 0 || model_.terms.fdm);
  return out;
}

std::optional<TlOutput> TlCompensator::push(Time t, const Vec3& flux_nT, double scalar_nT) {
  const bool finite = flux_nT.allFinite() && std::isfinite(scalar_nT) &&
                      (use_scalar_as_bt_ ? scalar_nT > 0.0 : flux_nT.norm() > 0.0);
  if (!finite) {
    ++rejected_non_finite_;
    // The chain is broken: what is held is finished with a one-sided difference.
    return flush();
  }
  if (held_count_ > 0 && t <= cur_.t) {
    ++rejected_time_reversal_;
    return std::nullopt;
  }
  std::optional<TlOutput> out;
  // A gap: finish the held chain, start again.
  const bool gap = held_count_ > 0 && (t - cur_.t).nanoseconds() * 2 > period_.nanoseconds() * 3;
  if (gap) {
    ++restarts_;
    out = flush();
  }
  Held s{t, flux_nT, scalar_nT, held_count_ == 0};
  if (model_.derivative == TlDerivative::kBackward) {
    const Vec3 d = held_count_ == 0 ? Vec3::Zero() : Vec3(flux_nT - cur_.b);
    const TlOutput o = emit(s, d);
    cur_ = s;
    held_count_ = 1;
    // A gap both finishes nothing (no sample is held back) and emits the new one.
    return o;
  }
  if (held_count_ == 0) {
    cur_ = s;
    held_count_ = 1;
    return out;
  }
  const Vec3 d = held_count_ == 1 ? Vec3(flux_nT - cur_.b) : Vec3((flux_nT - prev_.b) / 2);
  const TlOutput o = emit(cur_, d);
  prev_ = cur_;
  cur_ = s;
  held_count_ = 2;
  return o;
}

std::optional<TlOutput> TlCompensator::flush() {
  if (held_count_ == 0 || model_.derivative == TlDerivative::kBackward) {
    held_count_ = 0;
    return std::nullopt;
  }
  const Vec3 d = held_count_ == 2 ? Vec3(cur_.b - prev_.b) : Vec3::Zero();
  held_count_ = 0;
  return emit(cur_, d);
}

}  // namespace magvis::mag
