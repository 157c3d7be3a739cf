// ProxSuite's dense QP solver as the kernel calls it (proxqp.cpp): its templates compile in
// that translation unit alone.
#pragma once

#include <Eigen/Core>

#include <array>
#include <memory>

namespace wbc {

// min ½ xᵀ H x + gᵀ x  s.t.  A x = b,  l ≤ C x ≤ u, by ProxSuite's dense solver: created once
// per shape and warm-started from the previous solution (wbc.qp.ProxSuiteSolver._solve
// without its DAQP fallback); a failure other than running out of iterations is retried once,
// cold, with the infeasibility thresholds tightened (ProxSuite's 1e-4 misfires on nearly
// degenerate rows)
class ProxQP {
 public:
  struct Settings {
    double tolerance = 1e-7;  // eps_abs (eps_rel = 0)
    int max_iter = 50, max_iter_in = 10;
  };

  ProxQP();
  ~ProxQP();
  ProxQP(ProxQP&&) noexcept;
  ProxQP& operator=(ProxQP&&) noexcept;

  // true when solved (x written); false leaves the solver to start cold next time
  bool solve(const Settings& settings, const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
             const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::MatrixXd& C,
             const Eigen::VectorXd& l, const Eigen::VectorXd& u, Eigen::VectorXd& x);

  // the inequality rows' multipliers of the last solution (> 0 upper, < 0 lower bound)
  const Eigen::VectorXd& inequality_duals() const;

  // the next solve starts cold
  void reset() { shape_ = {-1, -1, -1}; }

  // the cold retries with tightened infeasibility tests so far (each one a fallback that
  // wbc.controller counts as ``solver_retry``)
  long retries() const { return retries_; }

 private:
  struct Solver;
  std::unique_ptr<Solver> solver_;
  std::array<int, 3> shape_{-1, -1, -1};
  long retries_ = 0;
};

}  // namespace wbc
