// ProxSuite's dense QP solver as the kernel calls it (proxqp.hpp).
#include "proxqp.hpp"

#include <proxsuite/proxqp/dense/dense.hpp>

namespace wbc {

struct ProxQP::Solver {
  proxsuite::proxqp::dense::QP<double> qp;
  Solver(int n, int n_eq, int n_in) : qp(n, n_eq, n_in) {}
};

ProxQP::ProxQP() = default;
ProxQP::~ProxQP() = default;
ProxQP::ProxQP(ProxQP&&) noexcept = default;
ProxQP& ProxQP::operator=(ProxQP&&) noexcept = default;

bool ProxQP::solve(const Settings& settings, const Eigen::MatrixXd& H, const Eigen::VectorXd& g,
                   const Eigen::MatrixXd& A, const Eigen::VectorXd& b, const Eigen::MatrixXd& C,
                   const Eigen::VectorXd& l, const Eigen::VectorXd& u, Eigen::VectorXd& x) {
  using namespace proxsuite::proxqp;
  const std::array<int, 3> shape{int(H.rows()), int(A.rows()), int(C.rows())};
  auto init_cold = [&](bool tightened) {
    solver_ = std::make_unique<Solver>(shape[0], shape[1], shape[2]);
    auto& s = solver_->qp.settings;
    s.eps_abs = settings.tolerance;
    s.eps_rel = 0.0;
    s.max_iter = settings.max_iter;
    s.max_iter_in = settings.max_iter_in;
    s.verbose = false;
    if (tightened) s.eps_primal_inf = s.eps_dual_inf = 1e-12;
    s.initial_guess = InitialGuessStatus::EQUALITY_CONSTRAINED_INITIAL_GUESS;
    solver_->qp.init(H, g, A, b, C, l, u);
  };
  if (shape != shape_ || !solver_) {
    init_cold(false);
    shape_ = shape;
  } else {
    solver_->qp.settings.initial_guess = InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
    solver_->qp.update(H, g, A, b, C, l, u);
  }
  solver_->qp.solve();
  const auto first = solver_->qp.results.info.status;
  if (first != QPSolverOutput::PROXQP_SOLVED && first != QPSolverOutput::PROXQP_MAX_ITER_REACHED) {
    ++retries_;
    init_cold(true);
    solver_->qp.solve();
    reset();  // the retry's settings are not for every step
  }
  if (solver_->qp.results.info.status != QPSolverOutput::PROXQP_SOLVED) {
    reset();  // start cold next time (the fallback solver, if any, takes this QP)
    return false;
  }
  x = solver_->qp.results.x;
  return true;
}

const Eigen::VectorXd& ProxQP::inequality_duals() const { return solver_->qp.results.z; }

}  // namespace wbc
