#pragma once

// The analytic operational-space controller of the compiled step (osc.cpp).
#include "qp.hpp"

namespace wbc {

// wbc.formulations.osc.AnalyticOSC (osc.cpp), for a fixed base without contacts (x = v̇). With
// the equality tasks of each level stacked into (J_k, b_k), level 0 (the hard tasks) first,
// from τ = 0, N = I:
//   v̇_p = M⁻¹ (τ − h),  J_p = J_k N,  F = Λ (b_k − J_k v̇_p),  τ += J_pᵀ F,  N −= M⁻¹ J_pᵀ Λ J_p,
//   Λ = (J_p M⁻¹ J_pᵀ + d² I)⁻¹, or U diag(1 / (σ_i² + d² + μ_i²)) Uᵀ where the singularity
//   damping acts (Spectrum, dynamic metric);
// a posture (Task::joint_space) at the lowest level enters last as τ += Nᵀ (M v̇* + h),
// v̇* = Aᵀ b (else τ += Nᵀ h), then τ += bias − h (the force tasks' τ_F). Inequality tasks are
// ignored (wbc.compiled_step reports them); the clipping to the actuator limits is Kernel::step's.
class AnalyticOSC {
 public:
  double damping = 1e-4;  // the constant d [units of σ]

  // the generalized torque τ (nv) for `levels` (level 0 first), with `damped` the directions
  // the singularity damping acted on; returns a Status
  int solve(Robot& robot, const Eigen::Ref<const Vec>& q,
            const std::vector<std::vector<Task*>>& levels, const Damping& singularity,
            Vec& tau, int& damped);

 private:
  Mat N_, J_, Jp_, Lam_, MinvJpT_;
  Vec b_, dv_, F_, dv_star_;
  Spectrum spectrum_;
  Eigen::LLT<Mat> llt_;
};

}  // namespace wbc
