#pragma once

// Task representations x = (x_p, x_r) of a frame task (Khatib 1987; the seeds' lecture 4):
// ẋ = E(x) J₀ q̇, so the task's rows are E J₀ and its drift E J̇₀ q̇ + Ė J₀ q̇. One
// implementation: the kernel's FrameTask and the Python path's FrameTask.compute
// (`wbc.tasks.frame`, through the bindings) both call these.
//
// Position coordinates, in a coordinate frame (origin o, axes R_c, z the axis), of the point
// p_l = R_cᵀ (p − o):
//   cartesian    x = p (world axes, no coordinate frame: the task's own path)
//   cylindrical  x = (ρ, θ, z), ρ = √(x² + y²), θ = atan2(y, x)
//   spherical    x = (ρ, θ, φ), ρ = |p_l|, θ = atan2(y, x) (azimuth), φ = atan2(√(x² + y²), z)
// Orientation representations of R (world ← frame):
//   log_map            e = log(R_d Rᵀ), rows J_ω (world axes)
//   euler_zxz          x = (ψ, θ, φ), R = R_z(ψ) R_x(θ) R_z(φ), θ ∈ [0, π]; rows E_R J_ω
//   quaternion         e = E⁺ (λ_d − λ) = 2 vec(λ_d ⊗ λ*), rows J_ω
//   direction_cosines  e = E⁺ (r_d − r) = ½ Σ r_i × r_d,i (columns r_i of R), rows J_ω
// The redundant ones (4 and 9 numbers, rank 3) enter through their left inverse E⁺ (E⁺ E = I
// on the manifold): their rows stay the 3 of the angular velocity and only the error is
// theirs, the classical quaternion and direction-cosine feedback (an E J₀ of 4 or 9 rows of
// rank 3 has no Λ to invert).
//
// Singularities (E unbounded): ρ = 0 and, spherical, sin φ = 0 (the axis); Euler sin θ = 0
// (gimbal lock). There the divisor d (ρ, √(x² + y²), sin θ) is replaced by the damped
//   d_ε = d for d ≥ ε,   (d² + ε²) / (2 ε) below   (C¹ at ε, ε/2 at d = 0),
// so E, ẋ and the drift stay bounded (by 2/ε and 4|v|²/ε²) and are exact beyond ε; and the
// feedback K_p e + K_d ė of the angle it divides (θ; spherical φ near ρ = 0) is scaled by
// σ = d / d_ε (1 beyond ε, 0 on the singularity): the demand it makes of the frame is then
// ~ d K_p e (an arc length's), so an angle undefined there that flips as the frame passes the
// singularity does not step the torques. At Euler gimbal lock ψ and φ apart are undefined but
// the turn about z, ψ + c φ (c = sign cos θ), is: its error keeps its whole feedback on ψ's
// row (whose sum with c φ's row is ω_z's), and φ's own fades by σ (`blend_at_lock`).
#include "common.hpp"

namespace wbc {

enum class Coordinates : int { cartesian = 0, cylindrical = 1, spherical = 2 };
enum class Representation : int { log_map = 0, euler_zxz = 1, quaternion = 2,
                                  direction_cosines = 3 };

// d_ε above (d ≥ 0)
inline double damped_divisor(double d, double eps) {
  return d >= eps ? d : (d * d + eps * eps) / (2.0 * eps);
}

// angle wrapped to (−π, π]
inline double wrap_angle(double a) {
  constexpr double kPi = 3.14159265358979323846;
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a <= 0.0) a += 2.0 * kPi;
  return a - kPi;
}

struct PositionCoordinates {
  Coordinates kind = Coordinates::cartesian;
  Vec3 origin = Vec3::Zero();
  Mat3 axes = Mat3::Identity();  // world ← coordinate frame
  double eps = 0.01;             // [m]

  // From the frame's world position p, velocity v, Jacobian rows J (3 × nv, world) and drift
  // a₀ = J̇ q̇: x, ẋ = E R_cᵀ v; J ← E R_cᵀ J; a₀ ← E R_cᵀ a₀ + D (D = Ė R_cᵀ v: the
  // centripetal and Coriolis terms of the coordinates); σ the feedback's scale (above)
  void map(const Vec3& p, const Vec3& v, Eigen::Ref<Mat> J, Eigen::Ref<Vec3> drift, Vec3& x,
           Vec3& xdot, Vec3& sigma) const;
  // x_d − x, the angles (θ) wrapped to (−π, π]
  Vec3 error(const Vec3& x_desired, const Vec3& x) const;
};

struct OrientationRepresentation {
  Representation kind = Representation::log_map;
  double eps = 0.05;  // of sin θ (euler_zxz)

  // euler_zxz: x, ẋ = E ω; J ← E J; a₀ ← E a₀ − E Ḃ ẋ (ω = B(x) ẋ, E = B⁻¹)
  void map(const Mat3& R, const Vec3& w, Eigen::Ref<Mat> J, Eigen::Ref<Vec3> drift, Vec3& x,
           Vec3& xdot) const;
  // euler_zxz: x_d − x, every angle wrapped to (−π, π]
  Vec3 error(const Vec3& x_desired, const Vec3& x) const;
  // euler_zxz near gimbal lock (σ = sin θ / (sin θ)_ε < 1), the errors e and ė of (ψ, θ, φ):
  //   e_ψ ← σ e_ψ + (1 − σ) wrap(e_ψ + c e_φ),  e_φ ← σ e_φ   (ė alike, unwrapped)
  // so that ψ + c φ keeps its error whole and φ's own feedback fades; nothing changes
  // beyond ε
  void blend_at_lock(const Vec3& x, Eigen::Ref<Vec3> e, Eigen::Ref<Vec3> de) const;
  // the error that the rows J_ω carry: quaternion, direction_cosines (above)
  Vec3 rotation_error(const Mat3& R_desired, const Mat3& R) const;
};

// (ψ, θ, φ) of R, θ ∈ [0, π]; at gimbal lock (sin θ < 1e-12) ψ = 0 and φ carries the turn
Vec3 euler_zxz(const Mat3& R);

}  // namespace wbc
