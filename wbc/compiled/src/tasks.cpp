// The joint-space, centroidal and wrench tasks of the compiled step: tasks.hpp.
#include "tasks.hpp"

namespace wbc {

void select_velocities(Term& term, const std::vector<int>& v_idx, int n, bool equality) {
  const int rows = static_cast<int>(v_idx.size());
  term.A = Mat::Zero(rows, n);
  for (int i = 0; i < rows; ++i) term.A(i, v_idx[i]) = 1.0;
  term.lower = term.upper = Vec::Zero(rows);
  term.equality = equality;
}

void PostureTask::set_gains(const Vec& kp_new, const Vec& kd_new) {
  check_gain(name, "kp", kp_new, kp.size());
  check_gain(name, "kd", kd_new, kd.size());
  kp = kp_new;
  kd = kd_new;
}

void PostureTask::compute(StepContext& ctx) {
  for (std::size_t i = 0; i < v_idx.size(); ++i) {
    const double e = target[i] - ctx.q[q_idx[i]];
    term.lower[i] = acceleration[i] + kd[i] * (velocity[i] - ctx.v[v_idx[i]]) + kp[i] * e;
  }
  term.upper = term.lower;
}

double LimitMarginTask::activation(double u) {
  u = std::min(std::max(u, 0.0), 1.0);
  return u * u * (3.0 - 2.0 * u);
}

void LimitMarginTask::setup(const Layout& layout) {
  const int na = int(v_idx.size());
  term.A = Mat::Zero(2 * na, layout.n);
  term.lower = term.upper = Vec::Zero(2 * na);
  term.equality = true;
}

void LimitMarginTask::compute(StepContext& ctx) {
  const int na = int(v_idx.size());
  for (int i = 0; i < na; ++i) {
    const double q = ctx.q[q_idx[i]], v = ctx.v[v_idx[i]];
    const double band = start * v_max[i];
    const double a_vel = activation((std::abs(v) / v_max[i] - start) / (1.0 - start));
    const double t_vel = -velocity_gain * (v - std::min(std::max(v, -band), band));
    const double inner = std::min(std::max(q, low[i]), high[i]);
    const double a_pos = activation(std::abs(q - inner) / margin[i]);
    const double t_pos = position_kp * (inner - q) - position_kd * v;
    term.A(i, v_idx[i]) = a_vel;
    term.A(na + i, v_idx[i]) = a_pos;
    term.lower[i] = a_vel * t_vel;
    term.lower[na + i] = a_pos * t_pos;
  }
  term.upper = term.lower;
}

double JointLimitsTask::viable(double q, double dq, double limit, double a_dt2, double dt, double dt2, double neg_a) {
  const double disc = a_dt2 * (a_dt2 - 4.0 * dq * dt + 8.0 * (limit - q));
  const double root =
      (-(2.0 * dq * dt + a_dt2) + std::sqrt(std::max(disc, 0.0))) / (2.0 * dt2);
  return disc >= 0.0 ? root : neg_a;
}

void JointLimitsTask::compute(StepContext& ctx) {
  const double dt = ctx.dt, dt2 = dt * dt;
  for (std::size_t i = 0; i < v_idx.size(); ++i) {
    const double q = ctx.q[q_idx[i]], dq = ctx.v[v_idx[i]], a = ddq_max[i];
    const double a_dt2 = a * dt2, dt_dq = dt * dq;
    const double pos_u = 2.0 * (q_max[i] - q - dt_dq) / dt2;
    const double pos_l = 2.0 * (q_min[i] - q - dt_dq) / dt2;
    const double via_u = viable(q, dq, q_max[i], a_dt2, dt, dt2, -a);
    const double via_l = viable(-q, -dq, -q_min[i], a_dt2, dt, dt2, -a);
    const double vel_u = (dq_max[i] - dq) / dt, vel_l = (-dq_max[i] - dq) / dt;
    double upper = std::min(std::min(pos_u, via_u), std::min(vel_u, a));
    double lower = std::max(std::max(pos_l, -via_l), std::max(vel_l, -a));
    if (lower > upper) {  // brake towards the middle of the range
      const double inward = q > 0.5 * (q_min[i] + q_max[i]) ? lower : upper;
      lower = upper = inward;
    }
    term.lower[i] = lower;
    term.upper[i] = upper;
  }
}

void CoMTask::set_gains(const Vec& kp_new, const Vec& kd_new) {
  check_gain(name, "kp", kp_new, 3);
  check_gain(name, "kd", kd_new, 3);
  kp = kp_new;
  kd = kd_new;
}

void CoMTask::setup(const Layout& layout) {
  term.A = Mat::Zero(rows.size(), layout.n);
  term.lower = term.upper = Vec::Zero(rows.size());
  term.equality = true;
}

void CoMTask::compute(StepContext& ctx) {
  const Robot& robot = ctx.robot;
  Vec3 c = offset, dc = d_offset, ddc = dd_offset;
  if (kind == 1) {  // Sinusoid.sample
    for (int i = 0; i < 3; ++i) {
      const double arg = omega[i] * ctx.t + phase[i];
      c[i] = offset[i] + amplitude[i] * std::sin(arg);
      dc[i] = amplitude[i] * omega[i] * std::cos(arg);
      ddc[i] = -amplitude[i] * (omega[i] * omega[i]) * std::sin(arg);
    }
  } else if (kind == 3) {
    waypoints.sample(ctx.t, c, dc, ddc);
  }
  const Vec3 acc =
      ddc + kd.cwiseProduct(dc - robot.dcom) + kp.cwiseProduct(c - robot.com);
  const Vec3 b = acc - robot.com_drift;
  const int nv = ctx.robot.nv;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    term.A.row(i).head(nv) = robot.Jcom.row(rows[i]);
    term.lower[i] = b[rows[i]];
  }
  term.upper = term.lower;
}

void ContactWrenchTask::setup(const Layout& layout) {
  term.A = Mat::Zero(6, layout.n);
  for (int i : sites) term.A.block<3, 3>(0, layout.contacts.sites[i].force_col).setIdentity();
  term.lower = term.upper = Vec::Zero(6);
  term.equality = true;
}

void ContactWrenchTask::compute(StepContext& ctx) {
  Mat3 R;
  Vec3 p_o, p_c;
  ctx.robot.placement(slot, R, p_o);
  for (int i : sites) {
    const ContactSite& c = ctx.contacts.sites[i];
    if (!c.active) {  // an inactive contact contributes nothing
      term.A.block<6, 3>(0, c.force_col).setZero();
      continue;
    }
    term.A.block<3, 3>(0, c.force_col).setIdentity();
    ctx.robot.placement(c.slot, R, p_c);
    const Vec3 r = p_c - p_o;
    auto S = term.A.block<3, 3>(3, c.force_col);  // [r]×
    S << 0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0;
  }
}

void AngularMomentumTask::set_gains(const Vec& kp_new, const Vec& kd_new) {  // k_p only
  check_gain(name, "kp", kp_new, 3);
  check_gain(name, "kd", kd_new, 0);
  kp = kp_new;
}

void AngularMomentumTask::setup(const Layout& layout) {
  data = dynamics::make_data(layout.model);
  term.A = Mat::Zero(rows.size(), layout.n);
  term.lower = term.upper = Vec::Zero(rows.size());
  term.equality = true;
}

void AngularMomentumTask::compute(StepContext& ctx) {
  dynamics::centroidal_map_rate(ctx.robot.model, *data, ctx.q, ctx.v, Ag, dAg);
  const Vec h = Ag * ctx.v;
  const Vec dh = dAg * ctx.v;
  const int nv = ctx.robot.nv;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const int r = rows[i];
    const double kdot = rate[r] + kp[r] * (value[r] - h[3 + r]);
    term.A.row(i).head(nv) = Ag.row(3 + r);
    term.lower[i] = kdot - dh[3 + r];
  }
  term.upper = term.lower;
}

void TorqueLimitsTask::compute(StepContext& ctx) {
Robot& r = ctx.robot;
const int nv = r.nv;
for (int i = 0; i < r.na(); ++i) {
  const int j = r.actuated[i];
  term.A.row(i).head(nv) = r.M.row(j);
  for (const ContactSite& c : ctx.contacts.sites)
    term.A.block<1, 3>(i, c.force_col) = -r.frames[c.slot].J.block<3, 1>(0, j).transpose();
  term.lower[i] = scale * r.tau_min[i] - r.bias[j];
  term.upper[i] = scale * r.tau_max[i] - r.bias[j];
}
}

}  // namespace wbc
