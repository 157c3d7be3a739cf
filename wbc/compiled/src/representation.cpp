// Task representations: representation.hpp.
#include "representation.hpp"

#include <Eigen/Geometry>

namespace wbc {

void PositionCoordinates::map(const Vec3& p, const Vec3& v, Eigen::Ref<Mat> J,
                              Eigen::Ref<Vec3> drift, Vec3& x, Vec3& xdot, Vec3& sigma) const {
  const Vec3 pl = axes.transpose() * (p - origin), vl = axes.transpose() * v;
  const Vec3 al = axes.transpose() * drift;
  const Mat Jl = axes.transpose() * J;
  const double r = std::hypot(pl[0], pl[1]);
  const double c = r > 0.0 ? pl[0] / r : 1.0, s = r > 0.0 ? pl[1] / r : 0.0;
  const double theta = std::atan2(pl[1], pl[0]);
  const double v_t = -s * vl[0] + c * vl[1];  // tangential (azimuthal) speed
  Mat3 E;
  Vec3 D;
  if (kind == Coordinates::cylindrical) {
    // ρ̇ = c v_x + s v_y, θ̇ = v_t / ρ, ż = v_z; ρ̈ ∋ v_t² / ρ, θ̈ ∋ −2 ρ̇ v_t / ρ²
    const double rd = damped_divisor(r, eps);
    E << c, s, 0.0, -s / rd, c / rd, 0.0, 0.0, 0.0, 1.0;
    const double r_dot = c * vl[0] + s * vl[1];
    D << v_t * v_t / rd, -2.0 * r_dot * v_t / (rd * rd), 0.0;
    x << r, theta, pl[2];
    sigma << 1.0, r / rd, 1.0;
  } else {
    // unit vectors e_ρ, e_θ, e_φ; ρ̇ = e_ρ·v, θ̇ = e_θ·v / ρ_xy, φ̇ = e_φ·v / ρ
    const double rho = pl.norm();
    const double sp = rho > 0.0 ? r / rho : 0.0, cp = rho > 0.0 ? pl[2] / rho : 1.0;
    const Vec3 e_rho(c * sp, s * sp, cp), e_theta(-s, c, 0.0), e_phi(c * cp, s * cp, -sp);
    const double rhod = damped_divisor(rho, eps), rd = damped_divisor(r, eps);
    E.row(0) = e_rho.transpose();
    E.row(1) = e_theta.transpose() / rd;
    E.row(2) = e_phi.transpose() / rhod;
    const double v_r = e_rho.dot(vl), v_p = e_phi.dot(vl);
    // ρ̈ ∋ (v_φ² + v_θ²)/ρ, θ̈ ∋ −2 v_θ (v_ρ sin φ + v_φ cos φ)/ρ_xy²,
    // φ̈ ∋ −2 v_ρ v_φ / ρ² + cos φ v_θ² / (ρ ρ_xy)
    D << (v_p * v_p + v_t * v_t) / rhod, -2.0 * v_t * (v_r * sp + v_p * cp) / (rd * rd),
        -2.0 * v_r * v_p / (rhod * rhod) + cp * v_t * v_t / (rhod * rd);
    x << rho, theta, std::atan2(r, pl[2]);
    sigma << 1.0, r / rd, rho / rhod;
  }
  xdot = E * vl;
  J = E * Jl;
  drift = E * al + D;
}

Vec3 PositionCoordinates::error(const Vec3& x_desired, const Vec3& x) const {
  Vec3 e = x_desired - x;
  if (kind != Coordinates::cartesian) e[1] = wrap_angle(e[1]);  // θ, both kinds
  return e;
}

Vec3 euler_zxz(const Mat3& R) {
  const double s = std::hypot(R(0, 2), R(1, 2));
  const double theta = std::atan2(s, R(2, 2));
  if (s < 1e-12) {
    if (R(2, 2) > 0.0) return {0.0, 0.0, std::atan2(R(1, 0), R(0, 0))};
    return {0.0, theta, std::atan2(-R(0, 1), R(0, 0))};
  }
  return {std::atan2(R(0, 2), -R(1, 2)), theta, std::atan2(R(2, 0), R(2, 1))};
}

void OrientationRepresentation::map(const Mat3& R, const Vec3& w, Eigen::Ref<Mat> J,
                                    Eigen::Ref<Vec3> drift, Vec3& x, Vec3& xdot) const {
  x = euler_zxz(R);
  const double cs = std::cos(x[0]), ss = std::sin(x[0]);
  const double ct = std::cos(x[1]), st = std::sin(x[1]);
  const double sd = damped_divisor(st, eps);
  // ω = B ẋ, B = [e_z, R_z(ψ) e_x, R_z(ψ) R_x(θ) e_z]; E = B⁻¹ with sin θ damped
  Mat3 E;
  E << -ss * ct / sd, cs * ct / sd, 1.0, cs, ss, 0.0, ss / sd, -cs / sd, 0.0;
  xdot = E * w;
  const double dpsi = xdot[0], dth = xdot[1], dphi = xdot[2];
  // Ḃ ẋ = θ̇ d(R_z e_x)/dt + φ̇ d(R_z R_x e_z)/dt
  const Vec3 Bdot_xdot =
      dth * dpsi * Vec3(-ss, cs, 0.0) +
      dphi * Vec3(cs * st * dpsi + ss * ct * dth, ss * st * dpsi - cs * ct * dth, -st * dth);
  J = E * J;
  drift = E * (Vec3(drift) - Bdot_xdot);
}

Vec3 OrientationRepresentation::error(const Vec3& x_desired, const Vec3& x) const {
  Vec3 e = x_desired - x;
  for (int i = 0; i < 3; ++i) e[i] = wrap_angle(e[i]);
  return e;
}

void OrientationRepresentation::blend_at_lock(const Vec3& x, Eigen::Ref<Vec3> e,
                                              Eigen::Ref<Vec3> de) const {
  const double st = std::sin(x[1]);
  const double sigma = st / damped_divisor(st, eps);
  if (sigma >= 1.0) return;
  const double c = std::cos(x[1]) >= 0.0 ? 1.0 : -1.0;
  e[0] = sigma * e[0] + (1.0 - sigma) * wrap_angle(e[0] + c * e[2]);
  e[2] *= sigma;
  de[0] += (1.0 - sigma) * c * de[2];
  de[2] *= sigma;
}

Vec3 OrientationRepresentation::rotation_error(const Mat3& R_desired, const Mat3& R) const {
  if (kind == Representation::direction_cosines) {
    Vec3 e = Vec3::Zero();
    for (int i = 0; i < 3; ++i) e += R.col(i).cross(R_desired.col(i));
    return 0.5 * e;
  }
  if (kind == Representation::quaternion) {
    const Eigen::Quaterniond lam(R), lam_d(R_desired);
    // λ_d and −λ_d are one rotation: the one on λ's side
    const double sign = lam.coeffs().dot(lam_d.coeffs()) < 0.0 ? -1.0 : 1.0;
    const Vec3 eps_ = lam.vec(), eps_d = sign * lam_d.vec();
    const double eta = lam.w(), eta_d = sign * lam_d.w();
    return 2.0 * (eta * eps_d - eta_d * eps_ + eps_.cross(eps_d));
  }
  throw std::logic_error("rotation_error: the log map's error is pinocchio::log3");
}

}  // namespace wbc
