// The weighted and hierarchical QPs of the compiled step: the methods of QPFormulation and
// Spectrum (qp.hpp).
#include "qp.hpp"

namespace wbc {

int QPFormulation::solve(Robot& robot, const Eigen::Ref<const Vec>& q,
            const std::vector<Term*>& hard, const std::vector<std::vector<Task*>>& levels,
            int n, Vec& x, int& damped) {
  recorded.clear();
  if (hierarchical) return solve_hierarchy(robot, q, hard, levels, n, x, damped);
  // the costs from the last level up (each level's damping reference x_ref is the
  // unconstrained minimiser of the levels below)
  const int L = static_cast<int>(levels.size());
  H_below_.setZero(n, n);
  g_below_.setZero(n);
  damped = 0;
  for (int k = L - 1; k >= 0; --k) {
    bool have_ref = false;
    for (Task* task : levels[k]) {
      if (!task->term.equality) continue;
      compute_cost(robot, q, *task, have_ref);
      damped += task->cost.damped;
    }
    for (Task* task : levels[k])
      if (task->term.equality) add_cost(task->cost, H_below_, g_below_);
  }
  // summed again from the first level down, in the stack's order
  H_.setZero(n, n);
  g_.setZero(n);
  for (int k = 0; k < L; ++k)
    for (Task* task : levels[k])
      if (task->term.equality) add_cost(task->cost, H_, g_);
  const int n_eq = stack_constraints(hard, levels, n);
  regularize(H_);
  // QPSolver.solve: scale the objective so that max |H_ii| = 1
  const double scale = H_.size() ? H_.diagonal().cwiseAbs().maxCoeff() : 1.0;
  if (!std::isfinite(scale)) return kQPFailed;
  if (scale > 0.0) {
    H_ /= scale;
    g_ /= scale;
  }
  // the equalities eliminated (y: the free columns), or handed to the solver (y = x)
  const bool reduced = n_eq > 0 && elimination.enabled &&
                       elimination.reduce(H_, g_, A_, b_, C_, l_, u_);
  const EqualityElimination& e = elimination;
  if (reduced && e.split_changed) reset();
  const Mat &H = reduced ? e.Hr : H_, &A = reduced ? e.A0 : A_, &C = reduced ? e.Cr : C_;
  const Vec &g = reduced ? e.gr : g_, &b = reduced ? e.b0 : b_, &l = reduced ? e.lr : l_,
            &u = reduced ? e.ur : u_;
  Vec& y = reduced ? y_ : x;
  const int status = solve_qp(main_, H, g, A, b, C, l, u, y);
  if (status != kSolved) {
    levels_solved = 0;
    return status;
  }
  if (reduced) e.recover(y_, x);
  if (!x.allFinite()) {
    reset();
    return kNonFiniteSolution;
  }
  return kSolved;
}

int QPFormulation::solve_hierarchy(Robot& robot, const Eigen::Ref<const Vec>& q,
                      const std::vector<Term*>& hard,
                      const std::vector<std::vector<Task*>>& levels, int n, Vec& x,
                      int& damped) {
  damped = 0;
  failed_level = 0;
  hard_inconsistent = 0.0;
  levels_solved = int(levels.size());
  const int n_eq = stack_constraints(hard, levels, n), n_in = int(C_.rows());
  if (n_eq > 0) {  // x₀ = A⁺ b by the QR of Aᵀ P = Q R; Z = the last n − rank columns of Q
    qr_null_.compute(A_.transpose());
    const int rank = pivoted_qr_rank(qr_null_);
    Q_ = qr_null_.householderQ();
    const auto R = qr_null_.matrixQR().topLeftCorner(rank, rank)
                       .triangularView<Eigen::Upper>();
    Vec pb = qr_null_.colsPermutation().transpose() * b_;  // Pᵀ b
    Vec w = pb.head(rank);
    R.transpose().solveInPlace(w);
    x = Q_.leftCols(rank) * w;
    const double violation = (A_ * x - b_).cwiseAbs().maxCoeff();
    if (!(violation <= kEqualityTolerance * std::max(1.0, b_.cwiseAbs().maxCoeff()))) {
      // inconsistent: the controller's diagnosis names the rows
      levels_solved = 0;
      hard_inconsistent = violation;
      return kQPFailed;
    }
    Z_ = Q_.rightCols(n - rank);
  } else {
    x.setZero(n);
    Z_.setIdentity(n, n);
  }
  if (int(level_solvers_.size()) < int(levels.size())) level_solvers_.resize(levels.size());
  // the damped rows of the level above (in x), their targets t and μ²:
  //   w̄ ½ Σ_i (R_i x − t_i)² / μ_i²  joins the level's cost, w̄ its largest task weight
  R_.resize(0, n);
  t_down_.resize(0);
  mu_down_.resize(0);
  // a level not solved: below the first, the levels above it are kept (x is theirs)
  const auto failed = [&](std::size_t k, int status) {
    failed_level = int(k) + 1;
    levels_solved = int(k);
    return k == 0 ? status : int(kPartial);
  };
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const int r = int(Z_.cols());
    if (r == 0) break;  // fully determined: the lower levels cannot act
    Hz_.setZero(r, r);
    gz_.setZero(r);
    frozen_.resize(0, r);
    level_x0_ = &x;
    bool have_ref = false;
    double top_weight = 0.0;
    bool any_cost = false;
    for (Task* task : levels[k]) {
      if (!task->term.equality) return failed(k, kQPFailed);  // refused by wbc.compiled_step
      compute_cost(robot, q, *task, have_ref);
      top_weight = any_cost ? std::max(top_weight, task->weight) : task->weight;
      any_cost = true;
      const Cost& c = task->cost;
      if (c.support.empty()) continue;
      const auto Zs = Z_(c.support, Eigen::all);
      AZ_ = c.As * Zs;
      res_ = c.b;
      res_.noalias() -= c.As * x(c.support);
      if (c.W.size()) WAZ_.noalias() = c.W * AZ_;
      else WAZ_ = AZ_;
      Hz_.noalias() += task->weight * (AZ_.transpose() * WAZ_);
      gz_.noalias() -= task->weight * (WAZ_.transpose() * res_);
      if (c.damped > 0) AZ_ = c.kept * Zs;  // the undamped directions are frozen
      frozen_.conservativeResize(frozen_.rows() + AZ_.rows(), r);
      frozen_.bottomRows(AZ_.rows()) = AZ_;
    }
    if (R_.rows() > 0) {
      RZ_.noalias() = R_ * Z_;
      const Vec w = (any_cost ? top_weight : 1.0) * mu_down_.cwiseInverse();
      res_ = t_down_;
      res_.noalias() -= R_ * x;
      Hz_.noalias() += RZ_.transpose() * w.asDiagonal() * RZ_;
      gz_.noalias() -= RZ_.transpose() * w.cwiseProduct(res_);
      frozen_.conservativeResize(frozen_.rows() + RZ_.rows(), r);
      frozen_.bottomRows(RZ_.rows()) = RZ_;
    }
    // this level's damped rows, for the level below
    int n_down = 0;
    for (Task* task : levels[k]) n_down += task->cost.damped;
    damped += n_down;
    R_.setZero(n_down, n);
    t_down_.resize(n_down);
    mu_down_.resize(n_down);
    n_down = 0;
    for (Task* task : levels[k]) {
      const Cost& c = task->cost;
      if (c.damped == 0) continue;
      for (int i = 0; i < c.damped; ++i) R_.row(n_down + i)(c.support) = c.damped_rows.row(i);
      t_down_.segment(n_down, c.damped) = c.damped_b;
      mu_down_.segment(n_down, c.damped) = c.damped_mu_sq;
      n_down += c.damped;
    }
    regularize(Hz_);
    // the inequalities in z, without the rows z cannot move
    Cz_.noalias() = C_ * Z_;
    offset_.noalias() = C_ * x;
    movable_.clear();
    for (int i = 0; i < n_in; ++i)
      if (Cz_.row(i).norm() > kFrozenRowTolerance * C_.row(i).norm()) movable_.push_back(i);
    Czm_ = Cz_(movable_, Eigen::all);
    lz_ = l_(movable_) - offset_(movable_);
    uz_ = u_(movable_) - offset_(movable_);
    // the unconstrained minimiser, when feasible (as Python, 1e-9); else the level's QP
    llt_qp_.compute(Hz_);
    bool done = false;
    if (llt_qp_.info() == Eigen::Success) {
      z_ = -gz_;
      llt_qp_.solveInPlace(z_);
      if (z_.allFinite()) {
        Cy_.noalias() = Czm_ * z_;
        done = Czm_.rows() == 0 || ((Cy_ - lz_).minCoeff() >= -kFeasibilityTolerance &&
                                    (uz_ - Cy_).minCoeff() >= -kFeasibilityTolerance);
      }
    }
    if (!done) {
      const double scale = Hz_.diagonal().cwiseAbs().maxCoeff();
      if (!(std::isfinite(scale) && scale > 0.0)) return failed(k, kQPFailed);
      Hz_ /= scale;
      gz_ /= scale;
      A0_.resize(0, r);
      b0_.resize(0);
      const int status = solve_qp(level_solvers_[k], Hz_, gz_, A0_, b0_, Czm_, lz_, uz_, z_, k);
      if (status != kSolved) return failed(k, status);
    }
    x.noalias() += Z_ * z_;
    if (frozen_.rows() > 0) {  // Z ← Z null(frozen), by the QR of frozenᵀ
      qr_null_.compute(frozen_.transpose());
      const int rank = pivoted_qr_rank(qr_null_);
      Q_ = qr_null_.householderQ();
      Zn_.noalias() = Z_ * Q_.rightCols(r - rank);
      Z_.swap(Zn_);
    }
    reached_.noalias() = C_ * x;
    l_ = l_.cwiseMin(reached_);
    u_ = u_.cwiseMax(reached_);
  }
  return kSolved;
}

int QPFormulation::stack_constraints(const std::vector<Term*>& hard,
                        const std::vector<std::vector<Task*>>& levels, int n) {
  int n_eq = 0, n_in = 0;
  for (Term* t : hard) (t->equality ? n_eq : n_in) += int(t->A.rows());
  for (const auto& level : levels)
    for (Task* t : level)
      if (!t->term.equality) n_in += int(t->term.A.rows());
  A_.resize(n_eq, n);
  b_.resize(n_eq);
  C_.resize(n_in, n);
  l_.resize(n_in);
  u_.resize(n_in);
  int ie = 0, ii = 0;
  auto put_ineq = [&](const Term& term) {
    const int m = int(term.A.rows());
    C_.middleRows(ii, m) = term.A;
    l_.segment(ii, m) = term.lower.cwiseMax(-1e20);  // ProxSuite wants finite bounds
    u_.segment(ii, m) = term.upper.cwiseMin(1e20);
    ii += m;
  };
  for (Term* t : hard) {
    const int m = int(t->A.rows());
    if (t->equality) {
      A_.middleRows(ie, m) = t->A;
      b_.segment(ie, m) = t->lower;
      ie += m;
    } else {
      put_ineq(*t);
    }
  }
  for (const auto& level : levels)
    for (Task* t : level)
      if (!t->term.equality) put_ineq(t->term);
  return n_eq;
}

void QPFormulation::reset() {
  main_.proxqp.reset();
  for (SolverState& state : level_solvers_) state.proxqp.reset();
}

void QPFormulation::regularize(Mat& H) {  // base.regularize
  const double diag = H.size() ? H.diagonal().cwiseAbs().maxCoeff() : 1.0;
  H.diagonal().array() += kHessianRegularization * std::max(diag, 1.0);
}

const Vec* QPFormulation::reference(bool& have_ref) {
  if (!have_ref) {
    have_ref = true;
    if ((H_below_.array() != 0.0).any()) {
      Mat Hr = H_below_;
      regularize(Hr);
      Eigen::LLT<Mat> llt(Hr);
      if (llt.info() != Eigen::Success)
        throw std::runtime_error("matrix is not positive definite");
      x_ref_ = llt.solve(-g_below_);
    } else {
      x_ref_.resize(0);
    }
  }
  return x_ref_.size() ? &x_ref_ : nullptr;
}

void QPFormulation::add_cost(const Cost& c, Mat& H, Vec& g) {
  H(c.support, c.support) += c.H;
  g(c.support) += c.g;
}

void QPFormulation::compute_cost(Robot& robot, const Eigen::Ref<const Vec>& q, Task& task, bool& have_ref) {
  const Term& term = task.term;
  const Mat& A = term.A;
  const Vec& b = term.lower;
  const int m = int(A.rows()), nv = robot.nv;
  Cost& out = task.cost;
  out.damped = 0;
  out.support.clear();
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    if ((A.col(j).array() != 0.0).any()) out.support.push_back(int(j));
  As_ = A(Eigen::all, out.support);
  const bool any = !out.support.empty();  // a task switched off has A = 0
  const bool forces = any && out.support.back() >= nv;
  if (forces) {  // base.residual_weight and task_cost: identity metric, no damping
    least_squares(b, nullptr, task.weight, out);
    return;
  }
  const bool dynamic_metric = dynamic && !task.euclidean;  // base.task_metric
  // a task with its own metric is not damped (base.task_cost: its rows' scale is a weight)
  if (any && !task.euclidean && damping.threshold != 0.0 && !clear_of_damping(m)) {
    const Spectrum& s = spectrum_;
    const int d = spectrum_.compute(As_, dynamic_metric ? &robot.M_inv(q) : nullptr,
                                    &out.support, damping, robot.M.trace());
    if (d > 0) {
      // about the level's starting point in the hierarchy, the levels' below here
      const Vec* x0 = hierarchical ? level_x0_ : reference(have_ref);
      const Vec residual = x0 ? Vec(b - A * (*x0)) : b;
      const Vec b_hat =
          b - s.U * ((Vec::Ones(m) - s.phi).cwiseProduct(s.U.transpose() * residual));
      Mat W;
      if (dynamic_metric) {  // Spectrum.damped_inertia
        const double delta = floor_of(s.sigma_sq);
        W = s.U * (s.phi.array() / (s.sigma_sq.array() + delta)).matrix().asDiagonal() *
            s.U.transpose();
        W = 0.5 * (W + W.transpose()).eval();
        const Vec diagonal = W.diagonal();  // W_λ's (Λ's grows without bound here)
        scale_by_length(task, &diagonal, W);
      } else {
        W = s.U * s.phi.asDiagonal() * s.U.transpose();
        scale_by_length(task, nullptr, W);
      }
      if (hierarchical) {  // base.task_cost's kept and damped rows
        const Mat rows = s.U.transpose() * As_;
        out.kept = rows.bottomRows(m - d);
        out.damped_rows = rows.topRows(d);
        out.damped_b = s.U.leftCols(d).transpose() * b_hat;
        out.damped_mu_sq = s.mu_sq.head(d);
      }
      least_squares(b_hat, &W, task.weight, out);
      out.damped = d;
      return;
    }
  }
  if (dynamic_metric && any) {
    // base.residual_weight: Λ = (A M⁻¹ Aᵀ + δ I)⁻¹
    Minv_s_ = robot.M_inv(q)(out.support, out.support);
    K_.noalias() = As_ * Minv_s_ * As_.transpose();
    const double delta = floor_of(K_.diagonal());
    K_.diagonal().array() += delta;
    llt_.compute(K_);
    if (llt_.info() != Eigen::Success)
      throw std::runtime_error("matrix is not positive definite");
    W_.setIdentity(m, m);
    llt_.solveInPlace(W_);
    W_ = 0.5 * (W_ + W_.transpose()).eval();
    const Vec diagonal = W_.diagonal();
    scale_by_length(task, &diagonal, W_);
    least_squares(b, &W_, task.weight, out);
  } else {
    // the identity (kinematic metric), or A = 0 (no support): a zero cost whatever the metric
    W_.resize(0, 0);
    if (any && scale_by_length(task, nullptr, W_)) least_squares(b, &W_, task.weight, out);
    else least_squares(b, nullptr, task.weight, out);
  }
}

bool QPFormulation::scale_by_length(const Task& task, const Vec* diagonal, Mat& W) {
  const int na = int(task.angular_rows.size());
  const int m = int(task.term.A.rows());
  if (!(task.length > 0.0) || na == 0 || na >= m) return false;
  Vec S = Vec::Ones(m);
  double ratio = 1.0;
  if (diagonal) {
    double lin = 0.0, ang = 0.0;
    for (int r : task.angular_rows) S[r] = 0.0;  // mark the angular rows
    for (int i = 0; i < m; ++i) (S[i] == 0.0 ? ang : lin) += (*diagonal)[i];
    ratio = (lin / (m - na)) / (ang / na);
  }
  const double s_sq = task.length * task.length * ratio;
  if (!(s_sq > 1.0)) return false;
  const double s = std::sqrt(s_sq);
  S.setOnes();
  for (int r : task.angular_rows) S[r] = s;
  if (W.size() == 0) {
    W = S.array().square().matrix().asDiagonal();
  } else {
    W = S.asDiagonal() * W * S.asDiagonal();
  }
  return true;
}

int Spectrum::compute(const Mat& Av, const Mat* Minv, const std::vector<int>* cols,
                      const Damping& damping, double trace_M) {
  damped = 0;
  const int m = int(Av.rows());
  if (damping.threshold == 0.0) return 0;
  // A_v A_vᵀ − ε² I positive definite → every g_i > ε, nothing damped
  const double eps_sq = damping.threshold * damping.threshold;
  K_.noalias() = Av * Av.transpose();
  K_.diagonal().array() -= eps_sq;
  llt_.compute(K_);
  if (llt_.info() == Eigen::Success) return 0;
  K_.diagonal().array() += eps_sq;
  Vec kappa, ss;
  Mat Wk, Uu;
  sym_eig(K_, kappa, Wk);
  if (Minv) {
    const Mat Minv_s = cols ? Mat((*Minv)(*cols, *cols)) : *Minv;
    sym_eig(Av * Minv_s * Av.transpose(), ss, Uu);
  } else {
    ss = kappa;
    Uu = Wk;
  }
  const double tiny = 1e-12 * kappa.sum() / m + 1e-300;
  const Mat WU = Wk.transpose() * Uu;
  Vec ig(m);
  for (int j = 0; j < m; ++j) {
    double sum = 0.0;
    for (int i = 0; i < m; ++i) sum += WU(i, j) * WU(i, j) / std::max(kappa[i], tiny);
    ig[j] = sum;
  }
  // np.argsort(inv_g_sq, kind="stable")[::-1]
  std::vector<int> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int c) { return ig[a] < ig[c]; });
  std::reverse(order.begin(), order.end());
  U.resize(m, m);
  sigma_sq.resize(m);
  inv_g_sq.resize(m);
  lam_sq.resize(m);
  Vec g_sq(m);
  for (int i = 0; i < m; ++i) {
    inv_g_sq[i] = ig[order[i]];
    sigma_sq[i] = ss[order[i]];
    U.col(i) = Uu.col(order[i]);
    g_sq[i] = 1.0 / inv_g_sq[i];
    lam_sq[i] = damping.damping_sq(std::sqrt(g_sq[i]));
  }
  int d = 0;
  for (int i = 0; i < m; ++i) d += (lam_sq[i] * kMaxPriorityRatio > g_sq[i]);
  if (d == 0) return 0;
  phi.setOnes(m);
  mu_sq.setZero(m);
  const double floor = 1.0 / trace_M;  // σ²/g² ≥ 1/λ_max(M) ≥ 1/tr(M): a round-off floor
  for (int i = 0; i < d; ++i) {
    phi[i] = g_sq[i] / (g_sq[i] + lam_sq[i]);
    mu_sq[i] = Minv ? lam_sq[i] * std::max(sigma_sq[i] * inv_g_sq[i], floor) : lam_sq[i];
  }
  damped = d;
  return d;
}

bool QPFormulation::clear_of_damping(int m) const {
  if (int(As_.cols()) != m) return false;
  const double eps_sq = damping.threshold * damping.threshold;
  for (int i = 0; i < m; ++i) {
    int nonzero = 0;
    double a = 0.0;
    for (Eigen::Index j = 0; j < As_.cols(); ++j)
      if (As_(i, j) != 0.0) {
        ++nonzero;
        a = As_(i, j);
      }
    if (nonzero != 1 || !(a * a > eps_sq)) return false;
  }
  return true;  // m rows, m columns, one entry each: the columns are distinct
}

void QPFormulation::least_squares(const Vec& b, const Mat* W, double weight, Cost& out) {
  if (hierarchical) {  // the level's QP forms (A Z)ᵀ W (A Z) itself
    out.As = As_;
    out.b = b;
    if (W) out.W = *W;
    else out.W.resize(0, 0);
    return;
  }
  if (W) {
    WA_.noalias() = (*W) * As_;
    out.H.noalias() = As_.transpose() * WA_;
    out.H *= weight;
    out.g.noalias() = WA_.transpose() * b;
    out.g *= -weight;
  } else {
    out.H.noalias() = As_.transpose() * As_;
    out.H *= weight;
    out.g.noalias() = As_.transpose() * b;
    out.g *= -weight;
  }
}

bool QPFormulation::active_set_solution(SolverState& state, const Mat& H, const Vec& g, const Mat& C,
                           const Vec& l, const Vec& u, Vec& y) {
  if (active_set_steps <= 0) return false;
  llt_qp_.compute(H);
  if (llt_qp_.info() != Eigen::Success) return false;
  yu_ = -g;
  llt_qp_.solveInPlace(yu_);
  if (!yu_.allFinite()) return false;
  const int n_in = int(C.rows()), k = int(C.cols());
  candidates_.clear();
  for (const Bound& b : state.active)  // the last rows at a bound, if still bounded there
    if (b.row < n_in && std::abs(b.upper ? u[b.row] : l[b.row]) < 1e19)
      candidates_.push_back(b);
  in_w_.assign(n_in, 0);
  for (int step = 0; step < active_set_steps; ++step) {
    // W: the candidates in order, each kept if independent of those before it. Columns of
    // V are L⁻¹ c_iᵀ, and Ls is the Cholesky factor of S = Vᵀ V = C_W H⁻¹ C_Wᵀ, grown a row
    // at a time: t = Ls⁻¹ Vᵀ v, pivot² = vᵀ v − tᵀ t
    held_.clear();
    V_.resize(k, int(candidates_.size()));
    Ls_.setZero(int(candidates_.size()), int(candidates_.size()));
    for (const Bound& b : candidates_) {
      const int w = int(held_.size());
      v_ = C.row(b.row).transpose();
      llt_qp_.matrixL().solveInPlace(v_);
      const double vv = v_.squaredNorm();
      t_.noalias() = V_.leftCols(w).transpose() * v_;
      Ls_.topLeftCorner(w, w).triangularView<Eigen::Lower>().solveInPlace(t_);
      const double pivot_sq = vv - t_.squaredNorm();
      if (!(pivot_sq > 1e-10 * vv)) continue;  // dependent on W (or a zero row)
      V_.col(w) = v_;
      Ls_.row(w).head(w) = t_.transpose();
      Ls_(w, w) = std::sqrt(pivot_sq);
      held_.push_back(b);
    }
    const int w = int(held_.size());
    if (w == 0) {
      y = yu_;
    } else {
      lam_.resize(w);
      for (int i = 0; i < w; ++i)
        lam_[i] = C.row(held_[i].row).dot(yu_) - (held_[i].upper ? u[held_[i].row] : l[held_[i].row]);
      const auto Lw = Ls_.topLeftCorner(w, w).triangularView<Eigen::Lower>();
      Lw.solveInPlace(lam_);
      Lw.transpose().solveInPlace(lam_);
      dy_.noalias() = V_.leftCols(w) * lam_;  // L⁻¹ C_Wᵀ λ
      llt_qp_.matrixU().solveInPlace(dy_);    // H⁻¹ C_Wᵀ λ
      y = yu_ - dy_;
    }
    if (!y.allFinite()) return false;
    Cy_.noalias() = C * y;
    candidates_.clear();
    bool optimal = true;
    for (int i = 0; i < w; ++i) {
      const bool sign_ok = held_[i].upper ? lam_[i] >= -tolerance : lam_[i] <= tolerance;
      if (sign_ok) candidates_.push_back(held_[i]);
      else optimal = false;
      in_w_[held_[i].row] = 1;
    }
    for (int r = 0; r < n_in; ++r) {
      if (in_w_[r]) continue;
      if (Cy_[r] > u[r] + tolerance) candidates_.push_back({r, true});
      else if (Cy_[r] < l[r] - tolerance) candidates_.push_back({r, false});
      else continue;
      optimal = false;
    }
    for (const Bound& b : held_) in_w_[b.row] = 0;
    if (optimal) {
      state.active = held_;
      return true;
    }
  }
  return false;
}

int QPFormulation::solve_qp(SolverState& state, const Mat& H, const Vec& g, const Mat& A, const Vec& b,
               const Mat& C, const Vec& l, const Vec& u, Vec& y, int level) {
  const int status = solve_own_or_external(state, H, g, A, b, C, l, u, y, level);
  if (record && status == kSolved) recorded.push_back({level, H, A, C, g, b, l, u, y});
  return status;
}

int QPFormulation::solve_own_or_external(SolverState& state, const Mat& H, const Vec& g,
                                         const Mat& A, const Vec& b, const Mat& C,
                                         const Vec& l, const Vec& u, Vec& y, int level) {
  if (external) {
    ++solver_calls;
    state.active.clear();
    std::optional<Vec> solution = external(level, H, g, A, b, C, l, u);
    if (!solution || solution->size() != H.rows()) return kQPFailed;
    y = *solution;
    return kSolved;
  }
  if (A.rows() == 0 && active_set_solution(state, H, g, C, l, u, y)) return kSolved;
  if (A.rows() == 0 && primal_active_set(state, H, g, C, l, u, y)) return kSolved;
  ++solver_calls;
  const int status = qp_solve(state, H, g, A, b, C, l, u, y);
  if (status != kSolved) {
    if (!fallback) return status;
    ++solver_fallbacks;
    std::optional<Vec> solution = fallback(level, H, g, A, b, C, l, u);
    if (!solution || solution->size() != H.rows() || !solution->allFinite()) return status;
    y = *solution;
    state.active.clear();  // the next warm start begins from no active bound
    return kSolved;
  }
  state.active.clear();
  const Vec& z = state.proxqp.inequality_duals();
  for (int r = 0; r < int(C.rows()) && r < z.size(); ++r)
    if (z[r] != 0.0) state.active.push_back({r, z[r] > 0.0});
  return kSolved;
}

bool QPFormulation::primal_active_set(SolverState& state, const Mat& H, const Vec& g, const Mat& C,
                         const Vec& l, const Vec& u, Vec& y) {
  if (active_set_steps <= 0) return false;
  const int n_in = int(C.rows()), k = int(C.cols());
  if (n_in > 0 && ((l.array() > tolerance).any() || (u.array() < -tolerance).any()))
    return false;  // y = 0 is not feasible
  llt_qp_.compute(H);
  if (llt_qp_.info() != Eigen::Success) return false;
  const auto L = llt_qp_.matrixL();
  row_norm_ = C.rowwise().norm();
  y.setZero(k);
  held_.clear();
  in_w_.assign(n_in, 0);
  const int max_iterations = 4 * (n_in + k) + 10;
  bool full_step = false;  // the last step reached the minimiser on W: p = 0 now
  for (int it = 0; it < max_iterations; ++it) {
    const int w = int(held_.size());
    gamma_ = g;
    gamma_.noalias() += H * y;
    L.solveInPlace(gamma_);
    V_.resize(k, w);
    for (int i = 0; i < w; ++i) V_.col(i) = C.row(held_[i].row).transpose();
    L.solveInPlace(V_);
    lam_.resize(w);
    dy_ = gamma_;
    if (w > 0) {
      lam_.noalias() = -V_.transpose() * gamma_;
      llt_s_.compute(V_.transpose() * V_);
      if (llt_s_.info() != Eigen::Success) return false;
      llt_s_.solveInPlace(lam_);
      dy_.noalias() += V_ * lam_;
    }
    llt_qp_.matrixU().solveInPlace(dy_);
    dy_ = -dy_;  // p
    if (!dy_.allFinite() || !lam_.allFinite()) return false;
    // p = 0 in exact arithmetic after a full step, or with W spanning the space (what is
    // computed is rounding, which must not pick a blocking row)
    const bool stationary =
        full_step || w >= k ||
        dy_.cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, y.cwiseAbs().maxCoeff());
    full_step = false;
    if (stationary) {
      int worst = -1;
      double most = -tolerance;
      for (int i = 0; i < w; ++i) {
        const double signed_lam = held_[i].upper ? lam_[i] : -lam_[i];
        if (signed_lam < most) {
          most = signed_lam;
          worst = i;
        }
      }
      if (worst < 0) {  // optimal on W; y must still be feasible (rounding checked)
        Cy_.noalias() = C * y;
        for (int r = 0; r < n_in; ++r) {
          const double slack = tolerance * std::max(1.0, row_norm_[r]);
          if (Cy_[r] > u[r] + slack || Cy_[r] < l[r] - slack) return false;
        }
        state.active = held_;
        return true;
      }
      in_w_[held_[worst].row] = 0;
      held_.erase(held_.begin() + worst);
      continue;
    }
    double alpha = 1.0;
    Bound blocking{-1, false};
    Cy_.noalias() = C * y;
    Cp_.noalias() = C * dy_;
    const double p_norm = dy_.norm();
    for (int r = 0; r < n_in; ++r) {
      if (in_w_[r]) continue;
      const double cp = Cp_[r];
      // a row along which p moves by more than rounding (a row dependent on W has c p = 0
      // in exact arithmetic: it must not join W)
      if (std::abs(cp) <= 1e-12 * row_norm_[r] * p_norm) continue;
      if (cp > 0.0 && u[r] < 1e19) {
        const double a = std::max(0.0, (u[r] - Cy_[r]) / cp);
        if (a < alpha) {
          alpha = a;
          blocking = {r, true};
        }
      } else if (cp < 0.0 && l[r] > -1e19) {
        const double a = std::max(0.0, (l[r] - Cy_[r]) / cp);
        if (a < alpha) {
          alpha = a;
          blocking = {r, false};
        }
      }
    }
    y.noalias() += alpha * dy_;
    if (blocking.row >= 0) {
      held_.push_back(blocking);
      in_w_[blocking.row] = 1;
    } else {
      full_step = true;
    }
  }
  return false;
}

int QPFormulation::qp_solve(SolverState& state, const Mat& H, const Vec& g, const Mat& A, const Vec& b,
               const Mat& C, const Vec& l, const Vec& u, Vec& x) {
  const ProxQP::Settings settings{tolerance, max_iter, max_iter_in};
  const long before = state.proxqp.retries();
  const bool solved = state.proxqp.solve(settings, H, g, A, b, C, l, u, x);
  solver_retries += state.proxqp.retries() - before;
  return solved ? kSolved : kQPFailed;
}

}  // namespace wbc
