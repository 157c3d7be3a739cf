// The point contacts (wbc.tasks.point_contact) and the base rows (wbc.constraints.base_dynamics)
// of the compiled step: task.hpp.
#include "task.hpp"

namespace wbc {

void Contacts::update(Robot& robot, const Eigen::Ref<const Vec>& v) {
  const int nv = robot.nv;
  for (ContactGroup& g : groups) {
    int rows = 0, pinned = 0;
    for (int i : g.members) {
      ContactSite& c = sites[i];
      FrameSlot& f = robot.frame(c.slot);  // also inactive: the torque and base rows read J
      c.movable = 0;
      if (c.active) {
        for (int a = 0; a < 3; ++a) {
          c.zero[a] = f.J.row(a).norm() <= kZeroRowTolerance;
          c.movable += !c.zero[a];
        }
      } else {
        c.zero = {true, true, true};
      }
      rows += c.movable;
      pinned += 3 - c.movable;
    }
    g.Jg.resize(rows, nv);
    g.bg.resize(rows);
    int r = 0;
    for (int i : g.members) {
      ContactSite& c = sites[i];
      if (!c.active) continue;
      FrameSlot& f = robot.frame(c.slot);
      const Eigen::Vector3d rhs = -f.drift.head<3>() - c.kc * (f.J.topRows<3>() * v);
      for (int a = 0; a < 3; ++a)
        if (!c.zero[a]) {
          g.Jg.row(r) = f.J.row(a);
          g.bg[r++] = rhs[a];
        }
    }
    if (g.members.size() > 1) {
      int rank = 0;
      if (rows > 0) {
        qr.compute(g.Jg);
        rank = pivoted_qr_rank(qr);
      }
      g.Qr.setIdentity(rows, rank);
      if (rows > 0) qr.householderQ().applyThisOnTheLeft(g.Qr);
      const Vec reduced = g.Qr.transpose() * g.bg;
      g.bg = g.Qr * reduced;  // the projected b_g
      Term& t = g.term;
      if (t.A.rows() != rank + pinned || t.A.cols() != n) {
        t.A.resize(rank + pinned, n);
        t.lower.resize(rank + pinned);
      }
      t.A.setZero();
      t.A.topLeftCorner(rank, nv).noalias() = g.Qr.transpose() * g.Jg;
      t.lower.setZero();
      t.lower.head(rank) = reduced;
      int p = rank;
      for (int i : g.members)
        for (int a = 0; a < 3; ++a)
          if (sites[i].zero[a]) t.A(p++, sites[i].force_col + a) = 1.0;
      t.upper = t.lower;
      t.equality = true;
    }
    r = 0;
    for (int i : g.members) {
      ContactSite& c = sites[i];
      for (int k = 0; k < c.movable; ++k) c.rhs[k] = g.bg[r++];
    }
  }
}

void PointContactTask::set_state(Contacts& contacts, bool is_active, double lower, double upper) {
  active = contacts.sites[site].active = is_active;
  fz_min = lower;
  fz_max = upper;
  cone_bounds();
}

void PointContactTask::cone_bounds() {
  cone.lower.setConstant(5, -kInf);
  cone.upper.setConstant(5, active ? 0.0 : kInf);
  if (active) {
    cone.lower[0] = fz_min;
    cone.upper[0] = fz_max;
  }
}

void PointContactTask::setup(const Layout& layout) {
  const int n = layout.n, force_col = layout.contacts.sites[site].force_col;
  term.A = Mat::Zero(3, n);
  term.lower = term.upper = Vec::Zero(3);
  term.equality = true;
  cone.A = Mat::Zero(5, n);
  // friction_rows: n, t1 − μ n, −t1 − μ n, t2 − μ n, −t2 − μ n with (t1, t2, n) = (x, y, z)
  const double D[5][3] = {{0, 0, 1}, {1, 0, -mu}, {-1, 0, -mu}, {0, 1, -mu}, {0, -1, -mu}};
  for (int r = 0; r < 5; ++r)
    for (int c = 0; c < 3; ++c) cone.A(r, force_col + c) = D[r][c];
  cone_bounds();
  cone.equality = false;
}

void BaseDynamics::setup(int nu, int n) {
  term.A = Mat::Zero(nu, n);
  term.lower = term.upper = Vec::Zero(nu);
  term.equality = true;
}

void BaseDynamics::compute(Robot& r, const Contacts& contacts) {
  const int nv = r.nv;
  for (std::size_t i = 0; i < r.unactuated.size(); ++i) {
    const int u = r.unactuated[i];
    term.A.row(i).head(nv) = r.M.row(u);
    for (const ContactSite& c : contacts.sites)
      term.A.block<1, 3>(i, c.force_col) = -r.frames[c.slot].J.block<3, 1>(0, u).transpose();
    term.lower[i] = -r.bias[u];
  }
  term.upper = term.lower;
}

void PointContactTask::compute(StepContext& ctx) {
  const ContactSite& c = ctx.contacts.sites[site];
  const FrameSlot& f = ctx.robot.frames[c.slot];
  const int nv = ctx.robot.nv;
  term.A.setZero();
  term.lower.setZero();
  int k = 0;
  for (int a = 0; a < 3; ++a)
    if (!c.zero[a]) {
      term.A.row(k).head(nv) = f.J.row(a);
      term.lower[k] = c.rhs[k];
      ++k;
    }
  for (int a = 0; a < 3; ++a)
    if (c.zero[a]) term.A(k++, c.force_col + a) = 1.0;
  term.upper = term.lower;
}

}  // namespace wbc
