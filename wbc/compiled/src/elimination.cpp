// The hard equalities eliminated before the solve (EqualityElimination, qp.hpp), and the
// symmetric eigendecomposition the costs share.
#include "qp.hpp"

namespace wbc {

void sym_eig(const Mat& S, Vec& w, Mat& V) {  // base._eigh (ascending, clipped at 0)
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()));
  if (es.info() != Eigen::Success) throw std::runtime_error("eigendecomposition failed");
  w = es.eigenvalues().cwiseMax(0.0);
  V = es.eigenvectors();
}

bool EqualityElimination::reduce(const Mat& H, const Vec& g, const Mat& A, const Vec& b, const Mat& C, const Vec& l, const Vec& u) {
  const int m = int(A.rows()), n = int(A.cols());
  const bool keep = int(dep.size()) == m && int(dep.size() + fr.size()) == n &&
                    factor(A) && lu_.rcond() >= kKeepSplit * chosen_rcond_;
  split_changed = !keep;
  if (!keep) {
    if (!choose(A) || !factor(A)) {
      dep.clear();
      return false;
    }
    chosen_rcond_ = lu_.rcond();
  }
  const int k = n - m;
  D_ = lu_.solve(A(Eigen::all, fr));
  xd0_ = lu_.solve(b);
  // the objective
  Hdf_ = H(dep, fr);
  T_ = H(dep, dep) * D_;
  T_ -= Hdf_;
  Hr = H(fr, fr);
  Hr.noalias() -= Hdf_.transpose() * D_;
  Hr.noalias() += D_.transpose() * T_;
  Hr = 0.5 * (Hr + Hr.transpose()).eval();
  hx_ = g;
  hx_.noalias() += H(Eigen::all, dep) * xd0_;
  gr = hx_(fr);
  gr.noalias() -= D_.transpose() * hx_(dep);
  // scaled again to max |Hr_ii| = 1 (as QPSolver.solve scales H): the eliminated directions
  // were the stiff ones (Talos: max |Hr_ii| ~ 3e-3), and the solver's absolute tolerance is
  // meant for a unit-scaled objective (unscaled, its x was 1e-2 from the exact solution)
  const double scale = Hr.size() ? Hr.diagonal().cwiseAbs().maxCoeff() : 1.0;
  if (!std::isfinite(scale)) return false;
  if (scale > 0.0) {
    Hr /= scale;
    gr /= scale;
  }
  // the inequalities, row by row: most rows (friction cones, bounds) touch few of d
  const int n_in = int(C.rows());
  Cr.resize(n_in, k);
  lr.resize(n_in);
  ur.resize(n_in);
  for (int r = 0; r < n_in; ++r) {
    Cr.row(r) = C(r, fr);
    double cx = 0.0;
    for (int j = 0; j < m; ++j) {
      const double c = C(r, dep[j]);
      if (c != 0.0) {
        Cr.row(r).noalias() -= c * D_.row(j);
        cx += c * xd0_[j];
      }
    }
    lr[r] = l[r] - cx;
    ur[r] = u[r] - cx;
  }
  A0.resize(0, k);
  b0.resize(0);
  return true;
}

void EqualityElimination::recover(const Vec& y, Vec& x) const {
  x.resize(int(dep.size() + fr.size()));
  x(fr) = y;
  x(dep) = xd0_ - D_ * y;
}

bool EqualityElimination::choose(const Mat& A) {  // d: the first m pivots of A_e's column-pivoted QR
  const int m = int(A.rows()), n = int(A.cols());
  qr_.setThreshold(kRankThreshold);
  qr_.compute(A);
  if (qr_.rank() < m) return false;
  const auto& perm = qr_.colsPermutation().indices();
  dep.assign(perm.data(), perm.data() + m);
  std::sort(dep.begin(), dep.end());
  fr.clear();
  for (int j = 0, i = 0; j < n; ++j) {
    if (i < m && dep[i] == j) ++i;
    else fr.push_back(j);
  }
  return true;
}

bool EqualityElimination::factor(const Mat& A) {
  lu_.compute(A(Eigen::all, dep));
  return lu_.rcond() > kMinRcond;
}

}  // namespace wbc
