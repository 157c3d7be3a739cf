// The analytic operational-space controller of the compiled step: AnalyticOSC (osc.hpp),
// wbc.formulations.osc.AnalyticOSC.solve without its clipping (Kernel::step's).
#include "osc.hpp"

namespace wbc {

int AnalyticOSC::solve(Robot& robot, const Eigen::Ref<const Vec>& q,
                       const std::vector<std::vector<Task*>>& levels,
                       const Damping& singularity, Vec& tau, int& damped) {
  const int nv = robot.nv;
  const Mat& Minv = robot.M_inv(q);
  const double d_sq = damping * damping, trace_M = robot.M.trace();
  tau.setZero(nv);
  N_.setIdentity(nv, nv);
  damped = 0;
  const Task* posture = nullptr;
  for (std::size_t k = 0; k < levels.size(); ++k) {
    const bool lowest = k + 1 == levels.size();
    int m = 0;
    for (const Task* task : levels[k])
      if (task->term.equality && !(lowest && task->joint_space())) m += int(task->term.A.rows());
    J_.resize(m, nv);
    b_.resize(m);
    m = 0;
    for (const Task* task : levels[k]) {
      if (!task->term.equality) continue;  // ignored (reported by wbc.compiled_step)
      if (lowest && task->joint_space()) {
        posture = task;  // the last one, as in Python
        continue;
      }
      const int rows = int(task->term.A.rows());
      J_.middleRows(m, rows) = task->term.A.leftCols(nv);
      b_.segment(m, rows) = task->term.lower;
      m += rows;
    }
    if (m == 0) continue;
    dv_ = tau - robot.h;
    dv_ = Minv * dv_;  // v̇_p = M⁻¹ (τ − h)
    Jp_.noalias() = J_ * N_;
    MinvJpT_.noalias() = Minv * Jp_.transpose();
    const int d = spectrum_.compute(Jp_, &Minv, nullptr, singularity, trace_M);
    if (d == 0) {  // Λ = (J_p M⁻¹ J_pᵀ + d² I)⁻¹
      Lam_.noalias() = Jp_ * MinvJpT_;
      Lam_.diagonal().array() += d_sq;
      llt_.compute(Lam_);
      if (llt_.info() != Eigen::Success) return kQPFailed;
      Lam_.setIdentity(m, m);
      llt_.solveInPlace(Lam_);
    } else {  // Λ = U diag(1 / (σ² + d² + μ²)) Uᵀ
      const Spectrum& s = spectrum_;
      Lam_.noalias() = s.U *
                       (s.sigma_sq.array() + d_sq + s.mu_sq.array()).inverse().matrix()
                           .asDiagonal() *
                       s.U.transpose();
      damped += d;
    }
    Lam_ = 0.5 * (Lam_ + Lam_.transpose()).eval();
    b_.noalias() -= J_ * dv_;
    F_.noalias() = Lam_ * b_;  // F = Λ (b − J v̇_p)
    tau.noalias() += Jp_.transpose() * F_;
    N_.noalias() -= MinvJpT_ * (Lam_ * Jp_);
  }
  if (posture) {  // τ += Nᵀ (M v̇* + h), v̇* = Aᵀ b (the posture's rows select joints)
    dv_star_.noalias() = posture->term.A.leftCols(nv).transpose() * posture->term.lower;
    dv_.noalias() = robot.M * dv_star_;
    dv_ += robot.h;
  } else {  // the null space held still against gravity and Coriolis
    dv_ = robot.h;
  }
  tau.noalias() += N_.transpose() * dv_;
  tau += robot.bias - robot.h;  // Σ Jᵀ F of the commanded wrenches (unified motion / force)
  return tau.allFinite() ? kSolved : kNonFiniteSolution;
}

}  // namespace wbc
