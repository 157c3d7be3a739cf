#pragma once

// The weighted and hierarchical QPs of the compiled step (qp.cpp, elimination.cpp).
#include "proxqp.hpp"
#include "task.hpp"

#include <functional>
#include <optional>

namespace wbc {

// --------------------------------------------------------------------------- formulation
// wbc.formulations.base: the residual metric, the singularity damping, the costs.
struct Damping {
  double threshold = 0.08;  // ε (0: off)
  double lam_max = 0.08;    // λ_max

  double damping_sq(double g) const {  // SingularityDamping.damping_sq
    if (threshold == 0.0) return 0.0;
    return lam_max * lam_max * std::max(1.0 - (g / threshold) * (g / threshold), 0.0);
  }
};

constexpr double kHessianRegularization = 1e-10;
constexpr double kMaxPriorityRatio = 1e6;

template <typename Derived>
double floor_of(const Eigen::MatrixBase<Derived>& sigma_sq) {  // base._floor
  return 1e-9 * sigma_sq.sum() / std::max<Eigen::Index>(sigma_sq.size(), 1) + 1e-12;
}

void sym_eig(const Mat& S, Vec& w, Mat& V);

// base.Spectrum and base.spectrum, shared by the QPs' task costs and the analytic OSC: for rows
// A_v on v̇, with K = A_v A_vᵀ = W diag(κ) Wᵀ and G = A_v M⁻¹ A_vᵀ = U diag(σ²) Uᵀ (G = K for the
// kinematic metric), the directions u_i in order of increasing kinematic gain
//   g_i = (Σ_k (w_kᵀ u_i)² / κ_k)^(−½),
// the damping λ_i² = Damping::damping_sq(g_i), φ_i = g_i² / (g_i² + λ_i²) and
// μ_i² = λ_i² max(σ_i² / g_i², 1 / tr M) (dynamic; λ_i² kinematic) on the first `damped`
// directions (φ = 1, μ² = 0 on the others).
struct Spectrum {
  Mat U;                                   // m × m, the u_i as columns
  Vec sigma_sq, inv_g_sq, lam_sq, phi, mu_sq;
  int damped = 0;

  // `damped` for the rows Av (m ≥ 1); 0 (U and the rest not set) when nothing is damped, at the
  // cost of one Cholesky factorisation when A_v A_vᵀ − ε² I is positive definite (every
  // g_i > ε). Minv: M⁻¹ on the columns `cols` of A_v (all columns when null) for the dynamic
  // metric, null for the kinematic one; trace_M = tr M.
  int compute(const Mat& Av, const Mat* Minv, const std::vector<int>* cols,
              const Damping& damping, double trace_M);

 private:
  Mat K_;
  Eigen::LLT<Mat> llt_;
};

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The hard equalities A_e x = b_e (m × n, rank m) eliminated by substitution before the solve,
// as placo does. The columns split into m dependent ones d, with A_d = A_e[:, d] invertible,
// and k = n − m free ones f:
//   x_d = A_d⁻¹ b_e − D x_f,   D = A_d⁻¹ A_f,   so  x = x₀ + Z y,  y = x_f,
// with x₀ = (A_d⁻¹ b_e on d, 0 on f) and Z = (−D on d, I on f). The QP in y has no equalities:
//   min ½ yᵀ (Zᵀ H Z) y + (Zᵀ (H x₀ + g))ᵀ y   s.t.   l − C x₀ ≤ C Z y ≤ u − C x₀,
//   Zᵀ H Z = H_ff − H_dfᵀ D + Dᵀ (H_dd D − H_df),   C Z = C_f − C_d D,
// and every solution satisfies A_e x = b_e to rounding, whatever the solver's tolerance. On
// Talos: 62 variables and 18 equalities become 44 variables. The split is the first m pivots of
// a column-pivoted QR of A_e, kept while A_d stays within 1e3 of its condition at the choice
// (the warm start then stays meaningful); a rank-deficient A_e is left to the solver.
struct EqualityElimination {
  static constexpr double kRankThreshold = 1e-9;  // |R_ii| ≤ 1e-9 |R_00|: rank deficient
  static constexpr double kKeepSplit = 1e-3;      // re-choose when rcond falls 1e3 below
  static constexpr double kMinRcond = 1e-12;      // A_d unusable

  bool enabled = true;
  bool split_changed = false;  // the last `reduce` chose new columns (cold start)
  std::vector<int> dep, fr;
  Mat Hr, Cr, A0;  // the reduced QP (A0: its 0 × k equality matrix)
  Vec gr, lr, ur, b0;

  // false: A_e is rank deficient (or A_d singular); keep the equalities in the QP
  bool reduce(const Mat& H, const Vec& g, const Mat& A, const Vec& b, const Mat& C,
              const Vec& l, const Vec& u);

  // x = x₀ + Z y
  void recover(const Vec& y, Vec& x) const;

 private:
  Eigen::ColPivHouseholderQR<Mat> qr_;
  Eigen::PartialPivLU<Mat> lu_;
  double chosen_rcond_ = 0.0;
  RowMat D_;
  Mat Hdf_, T_;
  Vec xd0_, hx_;

  bool choose(const Mat& A);

  bool factor(const Mat& A);
};

// wbc.formulations.weighted.WeightedQP and wbc.formulations.hierarchical.HierarchicalQP
class QPFormulation {
 public:
  struct Bound {  // a row of C y held at its upper or lower bound
    int row;
    bool upper;
  };

  // one ProxSuite instance (created per shape) and the warm start of its QP
  struct SolverState {
    ProxQP proxqp;
    std::vector<Bound> active;  // the rows at a bound in the last solution
  };

  bool dynamic = true;  // residual metric: Λ (dynamic) or identity (kinematic)
  Damping damping;
  double tolerance = 1e-7;
  int max_iter = 50, max_iter_in = 10;

  // wbc.formulations.weighted.WeightedQP.solve; returns a Status
  // hard: the level-0 terms (base rows first); levels: the tasks of levels 1, 2, …
  int solve(Robot& robot, const Eigen::Ref<const Vec>& q,
            const std::vector<Term*>& hard, const std::vector<std::vector<Task*>>& levels,
            int n, Vec& x, int& damped);

  // wbc.formulations.hierarchical.HierarchicalQP.solve, for levels of equality tasks (their
  // inequalities stay at level 0), damped rows handed down as there. Level 0's equalities
  // give x₀ (least squares) and an orthonormal
  // basis Z of their null space; then for each level k in priority order
  //   z = argmin Σ_i w_i ½ ‖A_i (x₀ + Z z) − b_i‖²_{W_i}   s.t.   l ≤ C (x₀ + Z z) ≤ u,
  // x₀ ← x₀ + Z z, Z ← Z null([A_i Z]_i), and every bound relaxed to include C x₀. The rows
  // z cannot move (‖C_r Z‖ ≤ 1e-4 ‖C_r‖) are left out of the level's QP, as in Python.
  int solve_hierarchy(Robot& robot, const Eigen::Ref<const Vec>& q,
                      const std::vector<Term*>& hard,
                      const std::vector<std::vector<Task*>>& levels, int n, Vec& x,
                      int& damped);

  // A_ x = b_ (the hard equalities) and l_ ≤ C_ x ≤ u_ (the hard inequalities, then the
  // levels'); returns the number of equality rows
  int stack_constraints(const std::vector<Term*>& hard,
                        const std::vector<std::vector<Task*>>& levels, int n);

  void reset();

  bool hierarchical = false;
  EqualityElimination elimination;
  int active_set_steps = 4;  // before ProxSuite (0: ProxSuite solves every QP)
  long solver_calls = 0;     // steps the active-set steps did not solve (ProxSuite did)
  long solver_retries = 0;   // ProxSuite's cold retries (ProxQP::retries), over every level
  long solver_fallbacks = 0;  // QPs the own path did not solve, handed to `fallback`
  int failed_level = 0;      // the hierarchy's level (1, 2, …) whose QP was not solved, else 0
  int levels_solved = 0;     // the levels solved at the last step (all: solved; 0: none)
  double hard_inconsistent = 0.0;  // the residual of inconsistent hard equalities, else 0
  int active_bounds() const { return int(main_.active.size()); }

 private:
  Mat H_below_, H_, A_, C_;
  Mat K_, W_, WA_, As_, Minv_s_;
  Spectrum spectrum_;
  Eigen::LLT<Mat> llt_, llt_qp_, llt_s_;
  std::vector<Bound> held_, candidates_;
  std::vector<char> in_w_;
  Mat V_, Ls_;
  Vec g_below_, g_, b_, l_, u_, x_ref_, y_, Cy_, Cp_, yu_, lam_, dy_, v_, t_, gamma_, row_norm_;
  SolverState main_;                       // the weighted QP's
  std::vector<SolverState> level_solvers_;  // the hierarchy's, one per level
  Eigen::ColPivHouseholderQR<Mat> qr_null_;
  Mat Q_, Z_, Zn_, Hz_, AZ_, WAZ_, frozen_, Cz_, Czm_, A0_, R_, RZ_;
  Vec res_, gz_, offset_, lz_, uz_, z_, reached_, b0_, t_down_, mu_down_;
  const Vec* level_x0_ = nullptr;  // the hierarchy's level start (its damping reference)
  std::vector<int> movable_;

  static constexpr double kEqualityTolerance = 1e-6;    // hierarchical.EQUALITY_TOLERANCE
  static constexpr double kFrozenRowTolerance = 1e-4;   // hierarchical.FROZEN_ROW_TOLERANCE
  static constexpr double kFeasibilityTolerance = 1e-9; // hierarchical.FEASIBILITY_TOLERANCE


  static void regularize(Mat& H);

  // the unconstrained minimiser of the levels below: regularize(H_below) x = −g_below
  const Vec* reference(bool& have_ref);

  static void add_cost(const Cost& c, Mat& H, Vec& g);

  // base.task_cost + base.least_squares_cost for an equality task on v̇. The products run over
  // the support of A (As_: those columns); the zero columns add nothing to any of them.
  void compute_cost(Robot& robot, const Eigen::Ref<const Vec>& q, Task& task, bool& have_ref);

  // A_v A_vᵀ − ε² I is positive definite without forming it: every row of As_ has one
  // non-zero entry a_i, in a column of its own (a posture's selection rows), and every a_i² > ε²
  bool clear_of_damping(int m) const;

  // base.length_scale and _scaled: W ← S W S, S = diag(1, s on the angular rows), s² =
  // max(1, L² mean_lin diag W₀ / mean_ang diag W₀) from the diagonal of the weight the metric
  // gives (Λ, or the damped W_λ; nullptr: the identity); `W` empty stands for the identity and
  // becomes diag(S²). False when s = 1 (W unchanged).
  static bool scale_by_length(const Task& task, const Vec* diagonal, Mat& W);

  // base.least_squares_cost on the support: H = w A_sᵀ W A_s, g = −w A_sᵀ W b
  void least_squares(const Vec& b, const Mat* W, double weight, Cost& out);

  // The QP without equalities, min ½ yᵀ H y + gᵀ y s.t. l ≤ C y ≤ u, solved exactly when a
  // few active-set steps find its solution. With W the rows held at a bound (d_W = u or l),
  //   y = y_u − H⁻¹ C_Wᵀ λ,   (C_W H⁻¹ C_Wᵀ) λ = C_W y_u − d_W,   y_u = −H⁻¹ g,
  // (Cholesky of H, positive definite after `regularize`) satisfies H y + g + C_Wᵀ λ = 0. It is
  // the solution when every other row is within the solver's tolerance ε of its bounds and
  // every λ has its sign (≥ −ε at an upper bound, ≤ ε at a lower one). Otherwise W becomes
  // the rows of W with the right sign plus the violated rows (a primal-dual active-set step),
  // up to `active_set_steps` times, then ProxSuite takes the step. A row dependent on those
  // already in W is left out (a corner's f_z = 0 makes its four friction rows f_t = ±μ f_z
  // dependent): W keeps full rank. W starts from the last step's active rows, so with no
  // bound active (the Panda arm, Talos standing) the step is one Cholesky solve.
  bool active_set_solution(SolverState& state, const Mat& H, const Vec& g, const Mat& C,
                           const Vec& l, const Vec& u, Vec& y);

  // the QP: the active-set steps when it has no equalities, else (or when they do not end)
  // ProxSuite, whose active rows (its z: > 0 upper, < 0 lower) start the next step's W
  int solve_qp(SolverState& state, const Mat& H, const Vec& g, const Mat& A, const Vec& b,
               const Mat& C, const Vec& l, const Vec& u, Vec& y, int level = 0);
  int solve_own_or_external(SolverState& state, const Mat& H, const Vec& g, const Mat& A,
                            const Vec& b, const Mat& C, const Vec& l, const Vec& u, Vec& y,
                            int level);

 public:
  // A solver named in Python (a `wbc.qp.QPSolver`: DAQP, any of qpsolvers'), called for every
  // QP the formulation poses instead of the kernel's own path: (level, H, g, A, b, C, l, u) ->
  // y, or None when it found no solution. Empty: the kernel's own path.
  using ExternalSolver = std::function<std::optional<Vec>(int, const Mat&, const Vec&,
                                                          const Mat&, const Vec&, const Mat&,
                                                          const Vec&, const Vec&)>;
  ExternalSolver external;
  // The exact solver (DAQP, from Python) a QP goes to when the own path (active-set steps,
  // ProxSuite and its cold retry) did not solve it; empty: none. Counted in solver_fallbacks.
  ExternalSolver fallback;
  // every QP of the last step and its solution, kept while `record` (the tests' KKT checks)
  struct PosedQP {
    int level;
    Mat H, A, C;
    Vec g, b, l, u, y;
  };
  bool record = false;
  std::vector<PosedQP> recorded;

 private:

  // The primal active-set method (Nocedal & Wright 2006, Algorithm 16.3) from y = 0 when y = 0
  // is feasible, as it is at every level of the hierarchy after the first (the bounds were
  // relaxed to the values reached) and often after the elimination. Each iteration solves the
  // step p on the working set W (rows held at a bound),
  //   H p + C_Wᵀ λ = −(H y + g),  C_W p = 0:  S λ = −Vᵀ γ,  p = −L⁻ᵀ (γ + V λ)
  // (H = L Lᵀ, V = L⁻¹ C_Wᵀ, S = Vᵀ V, γ = L⁻¹ (H y + g)), then moves along p up to the first
  // row it would cross and adds it to W; at p = 0 it drops the row whose multiplier has the
  // wrong sign (λ ≥ 0 at an upper bound, ≤ 0 at a lower one) or, with none, ends at the exact
  // solution. y stays feasible throughout; a row reached by a step is independent of W
  // (C_W p = 0, c p ≠ 0). Where the warm-started steps of `active_set_solution` cycle on
  // degenerate rows (many joint bounds at once), this ends; it is capped all the same.
  bool primal_active_set(SolverState& state, const Mat& H, const Vec& g, const Mat& C,
                         const Vec& l, const Vec& u, Vec& y);

  // wbc.qp.ProxSuiteSolver._solve without its DAQP fallback (proxqp.hpp)
  int qp_solve(SolverState& state, const Mat& H, const Vec& g, const Mat& A, const Vec& b,
               const Mat& C, const Vec& l, const Vec& u, Vec& x);
};

}  // namespace wbc
