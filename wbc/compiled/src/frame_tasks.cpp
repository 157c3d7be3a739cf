// The frame and force tasks of the compiled step and their references: tasks.hpp.
#include "tasks.hpp"

#include <pinocchio/spatial.hpp>

namespace wbc {

MinJerk min_jerk(double t, double t0, double duration) {
  if (duration <= 0.0) return {t >= t0 ? 1.0 : 0.0, 0.0, 0.0};
  const double tau = (t - t0) / duration;
  if (tau <= 0.0) return {};
  if (tau >= 1.0) return {1.0, 0.0, 0.0};
  return {std::pow(tau, 3) * (10.0 - 15.0 * tau + 6.0 * (tau * tau)),
          30.0 * (tau * tau) * ((1.0 - tau) * (1.0 - tau)) / duration,
          60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration)};
}

int Waypoints::segment(double t, MinJerk& mj) const {
  const int k = int(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  if (k < 0) {
    mj = {};
    return 0;
  }
  if (k >= int(times.size()) - 1) {
    mj = {1.0, 0.0, 0.0};
    return int(times.size()) - 2;
  }
  mj = min_jerk(t, times[k], times[k + 1] - times[k]);
  return k;
}

void Waypoints::sample(double t, Vec3& x, Vec3& dx, Vec3& ddx) const {
  if (times.size() == 1) {
    x = points.col(0);
    dx.setZero();
    ddx.setZero();
    return;
  }
  MinJerk mj;
  const int k = segment(t, mj);
  const Vec3 delta = points.col(k + 1) - points.col(k);
  x = points.col(k) + mj.s * delta;
  dx = mj.ds * delta;
  ddx = mj.dds * delta;
}

void OrientationWaypoints::sample(double t, Mat3& R, Vec3& w, Vec3& a) const {
  if (rotations.size() == 1) {
    R = rotations[0];
    w.setZero();
    a.setZero();
    return;
  }
  MinJerk mj;
  const int k = timing.segment(t, mj);
  R = rotations[k] * pinocchio::exp3(Vec3(mj.s * logs[k]));
  w = rotations[k] * (logs[k] * mj.ds);
  a = rotations[k] * (logs[k] * mj.dds);
}

void FrameTask::set_gains(const Vec& kp_new, const Vec& kd_new) {
  check_gain(name, "kp", kp_new, kp.size());
  check_gain(name, "kd", kd_new, kd.size());
  kp = kp_new;
  kd = kd_new;
}

void FrameTask::setup(const Layout& layout) {
  const int size = 3 * (int(linear) + int(angular));
  in_mask.assign(size, 0);
  for (int r : rows) in_mask[r] = 1;
  if (integral.size() != size) integral = Vec::Zero(size);
  err = derr = ff = drift = b6 = Vec::Zero(size);
  sigma = Vec::Ones(size);
  J6 = Mat::Zero(size, layout.nv);
  term.A = Mat::Zero(rows.size(), layout.n);
  term.lower = term.upper = Vec::Zero(rows.size());
  term.equality = true;
}

void FrameTask::reference_errors(StepContext& ctx) {
  FrameSlot& f = ctx.robot.frame(slot);
  int k = 0;
  if (linear) {
    Vec3 p = p_set, dp = dp_set, ddp = ddp_set;
    if (position_kind == 1) {  // Circle.sample
      const double phi = omega * ctx.t + phase, c = std::cos(phi), s = std::sin(phi);
      p = center;
      dp.setZero();
      ddp.setZero();
      p[e1] += radius * c;
      p[e2] += radius * s;
      dp[e1] = radius * omega * -s;
      dp[e2] = radius * omega * c;
      ddp[e1] = -radius * omega * omega * c;
      ddp[e2] = -radius * omega * omega * s;
    } else if (position_kind == 3) {
      position_wp.sample(ctx.t, p, dp, ddp);
    }
    J6.topRows<3>() = f.J.topRows<3>();
    drift.segment<3>(0) = f.drift.head<3>();
    if (coordinates.kind == Coordinates::cartesian) {
      err.segment<3>(0) = p - f.p;
      derr.segment<3>(0) = dp - f.velocity.head<3>();
    } else {
      Vec3 x, xdot, scale;
      coordinates.map(f.p, f.velocity.head<3>(), J6.topRows<3>(), drift.segment<3>(0), x,
                      xdot, scale);
      sigma.segment<3>(0) = scale;
      err.segment<3>(0) = coordinates.error(p, x);
      derr.segment<3>(0) = dp - xdot;
    }
    ff.segment<3>(0) = ddp;
    k = 3;
  }
  if (angular) {
    J6.middleRows<3>(k) = f.J.bottomRows<3>();
    drift.segment<3>(k) = f.drift.tail<3>();
    if (representation.kind == Representation::euler_zxz) {
      Vec3 a = angle_set, da = dangle_set, dda = ddangle_set, x, xdot;
      if (angle_kind == 3) angle_wp.sample(ctx.t, a, da, dda);
      representation.map(f.R, f.velocity.tail<3>(), J6.middleRows<3>(k), drift.segment<3>(k),
                         x, xdot);
      err.segment<3>(k) = representation.error(a, x);
      derr.segment<3>(k) = da - xdot;
      representation.blend_at_lock(x, err.segment<3>(k), derr.segment<3>(k));
      ff.segment<3>(k) = dda;
      return;
    }
    if (orientation_waypoints) orientation_wp.sample(ctx.t, R_ref, w_ref, a_ref);
    err.segment<3>(k) = representation.kind == Representation::log_map
                            ? Vec3(pinocchio::log3(Mat3(R_ref * f.R.transpose())))
                            : representation.rotation_error(R_ref, f.R);
    derr.segment<3>(k) = w_ref - f.velocity.tail<3>();
    ff.segment<3>(k) = a_ref;
  }
}

Mat3 FrameTask::task_rotation(StepContext& ctx) const {
  if (axes == Axes::world) return Mat3::Identity();
  if (axes == Axes::local) return ctx.robot.frame(slot).R;
  Mat3 Rt;
  Vec3 origin;
  ctx.robot.placement(task_frame_slot, Rt, origin);
  return Rt;
}

void FrameTask::rotate_to_task_axes(StepContext& ctx) {
  if (axes == Axes::world) return;
  const Mat3 RtT = task_rotation(ctx).transpose();
  for (Eigen::Index k = 0; k < err.size(); k += 3) {
    err.segment<3>(k) = RtT * err.segment<3>(k);
    derr.segment<3>(k) = RtT * derr.segment<3>(k);
    ff.segment<3>(k) = RtT * ff.segment<3>(k);
    drift.segment<3>(k) = RtT * drift.segment<3>(k);
    J6.middleRows<3>(k) = RtT * J6.middleRows<3>(k);  // a product: evaluated before assigning
  }
}

void FrameTask::advance_integral(double t, double dt) {
  if (t == integral_t) return;
  integral_t = t;
  for (Eigen::Index i = 0; i < integral.size(); ++i)
    integral[i] = in_mask[i] ? std::clamp(integral[i] + ki[i] * err[i] * dt, -ki_limit[i],
                                          ki_limit[i])
                             : 0.0;
}

void FrameTask::compute(StepContext& ctx) {
  reference_errors(ctx);
  rotate_to_task_axes(ctx);
  b6 = ff + sigma.cwiseProduct(kd.cwiseProduct(derr) + kp.cwiseProduct(err)) - drift;
  if (integrating) {
    advance_integral(ctx.t, ctx.dt);
    b6 += integral;
  }
  const int nv = ctx.robot.nv;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    term.A.row(i).head(nv) = J6.row(rows[i]);
    term.lower[i] = b6[rows[i]];
  }
  for (int i : gate_sites)
    if (ctx.contacts.sites[i].active) {  // the foot is held by its contacts
      term.A.setZero();
      term.lower.setZero();
      break;
    }
  term.upper = term.lower;
}

void ForceTask::setup(const Layout& layout) {
  linear = angular = true;
  rows = {0, 1, 2, 3, 4, 5};  // re-selected by compute
  FrameTask::setup(layout);
  n_cols = layout.n;
  if (observer) observer_data = dynamics::make_data(layout.model);
}

void ForceTask::observe(StepContext& ctx, const FrameSlot& f) {
  State& s = state;
  const pinocchio::Model& model = ctx.robot.model;
  p_.noalias() = ctx.robot.M * ctx.v;
  if (s.obs_started[0] == 0.0) {
    s.obs_p0 = p_;
    s.obs_started[0] = 1.0;
  } else {
    s.obs_integral += (joint_torques + s.obs_state_term + s.obs_r) * ctx.dt;
  }
  const Mat& C = dynamics::coriolis(model, *observer_data, ctx.q, ctx.v);
  const Vec& g = dynamics::gravity(model, *observer_data, ctx.q);
  s.obs_r = observer_gain.cwiseProduct(p_ - s.obs_p0 - s.obs_integral);
  s.obs_state_term.noalias() = C.transpose() * ctx.v;
  s.obs_state_term -= g;
  if (friction_known)  // the model's joint friction, out of the measured torque
    s.obs_state_term -= viscous_friction.cwiseProduct(ctx.v) +
                        coulomb_friction.cwiseProduct(Vec(ctx.v.array().sign()));
  Eigen::Matrix<double, 6, 6> JJt = f.J * f.J.transpose();
  JJt.diagonal().array() += 1e-6;  // λ² (wrench_from_joint_torque's damping 1e-3)
  JR_.noalias() = f.J * s.obs_r;
  s.measured = -JJt.partialPivLu().solve(Vec6(JR_));
}

void ForceTask::measure(const Robot& robot, const Vec3& p) {
  if (sensor_slot < 0) {
    state.measured.setConstant(kNaN);
    return;
  }
  Mat3 R_s;
  Vec3 p_s;
  robot.placement(sensor_slot, R_s, p_s);
  const Vec3 weight = tool_mass * Vec3(0.0, 0.0, -9.81);  // force.GRAVITY
  const Vec3 f = R_s * reading.head<3>() + weight;
  Vec3 m = Vec3::Zero();
  if (torque_sensor)
    m = R_s * reading.tail<3>() + (R_s * tool_com).cross(weight);
  m += (p_s - p).cross(f);
  state.measured << f, m;
}

void ForceTask::switch_modes(double t) {
  State& s = state;
  n_switches = 0;
  if (!switching) return;
  for (int i = 0; i < 6; ++i) {
    if (!force_axes[i]) continue;
    if (!s.in_force[i]) {
      const double r = reference[i];
      const double sign = r != 0.0 ? (std::isnan(r) ? r : sign_of(r)) : 0.0;
      const double value = sign != 0.0 ? s.measured[i] * sign : std::abs(s.measured[i]);
      if (std::isfinite(value) && value >= contact_threshold) {
        s.in_force[i] = true;
        s.switch_time[i] = t;
        s.switch_force[i] = s.measured[i];
        s.integral[i] = 0.0;
        switches[n_switches++] = {t, i, true};
      }
    } else if (t - s.switch_time[i] >= ramp_time && std::abs(reference[i]) < release_threshold) {
      s.in_force[i] = false;
      s.integral[i] = 0.0;
      switches[n_switches++] = {t, i, false};
    }
  }
}

void ForceTask::add_generalized_force(StepContext& ctx) {
  Robot& robot = ctx.robot;
  const FrameSlot& f = robot.frame(slot);
  State& s = state;
  if (observer) observe(ctx, f);
  else measure(robot, f.p);
  // the measured wrench and the twist in task axes (R_tᵀ per 3-block), as the reference is
  const Mat3 Rt = task_rotation(ctx);
  const bool rotated = axes != Axes::world;
  if (rotated) {
    s.measured.head<3>() = Rt.transpose() * Vec3(s.measured.head<3>());
    s.measured.tail<3>() = Rt.transpose() * Vec3(s.measured.tail<3>());
  }
  Vec6 twist = f.velocity;
  if (rotated) {
    twist.head<3>() = Rt.transpose() * Vec3(f.velocity.head<3>());
    twist.tail<3>() = Rt.transpose() * Vec3(f.velocity.tail<3>());
  }
  switch_modes(ctx.t);
  mask = motion_axes && !s.in_force;
  // desired_wrench
  Vec6 F_d = reference;
  for (int i = 0; i < 6; ++i)
    if (s.in_force[i] && std::isfinite(s.switch_time[i]) && ramp_time > 0.0)
      F_d[i] = s.switch_force[i] +
               min_jerk(ctx.t, s.switch_time[i], ramp_time).s * (reference[i] - s.switch_force[i]);
  // generalized_force
  Vec6 command = F_d - damping.cwiseProduct(twist);
  if (feedback()) {
    Vec6 error;
    for (int i = 0; i < 6; ++i)
      error[i] = std::isfinite(s.measured[i]) ? F_d[i] - s.measured[i] : 0.0;
    command = command + force_kp.cwiseProduct(error) + s.integral;
    // conditional integration: not while saturated in the direction the error pushes
    for (int i = 0; i < 6; ++i) {
      const bool saturated = std::abs(command[i]) >= force_limit[i] &&
                             sign_of(command[i]) == sign_of(error[i]);
      if (s.in_force[i] && !saturated) s.integral[i] += force_ki[i] * error[i] * ctx.dt;
      s.integral[i] = s.in_force[i] ? std::min(std::max(s.integral[i], -integral_limit[i]),
                                               integral_limit[i])
                                    : 0.0;
    }
  }
  for (int i = 0; i < 6; ++i) {
    command[i] = s.in_force[i]
                     ? std::min(std::max(command[i], -force_limit[i]), force_limit[i])
                     : 0.0;
    s.desired[i] = s.in_force[i] ? F_d[i] : kNaN;
  }
  s.commanded = command;
  if (motion_compensation > 0.0)
    for (int i = 0; i < 6; ++i)
      if (mask[i] && std::isfinite(s.measured[i]))
        command[i] += motion_compensation * s.measured[i];
  // τ_F = Jᵀ blkdiag(R_t, R_t) F_cmd (world axes, about the frame's origin); nothing when
  // F_cmd = 0
  if ((command.array() != 0.0).any()) {
    if (rotated) {
      command.head<3>() = Rt * Vec3(command.head<3>());
      command.tail<3>() = Rt * Vec3(command.tail<3>());
    }
    robot.bias.noalias() += f.J.transpose() * command;
  }
}

void ForceTask::compute(StepContext& ctx) {
  reference_errors(ctx);
  rotate_to_task_axes(ctx);
  b6 = ff + kd.cwiseProduct(derr) + kp.cwiseProduct(err);  // ẍ* (frame_pose law)
  rows.clear();
  for (int i = 0; i < 6; ++i)
    if (mask[i] || state.in_force[i]) rows.push_back(i);
  const int m = int(rows.size()), nv = ctx.robot.nv;
  if (term.A.rows() != m) {
    term.A = Mat::Zero(m, n_cols);
    term.lower.resize(m);
  }
  for (int k = 0; k < m; ++k) {
    const int i = rows[k];
    term.A.row(k).head(nv) = J6.row(i);
    term.lower[k] = (state.in_force[i] ? 0.0 : b6[i]) - drift[i];
  }
  term.upper = term.lower;
}

}  // namespace wbc
