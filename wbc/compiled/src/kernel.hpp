#pragma once

// The compiled control step of wbc: the same step as the Python path, in one call.
//
//     (q, v) -> model update -> every task's linear term -> weighted or hierarchical QP -> tau
//                                                        or the analytic OSC (osc.cpp)   -> tau
//
// The QP: the hard equalities eliminated (EqualityElimination), then warm-started active-set
// steps that end at the exact solution (QPFormulation::active_set_solution), where they do not
// and y = 0 is feasible the primal active-set method (QPFormulation::primal_active_set), and
// ProxSuite's C++ solver for what is left.
//
// Python builds a `Kernel` from the controller's objects (wbc/compiled/__init__.py): the
// Pinocchio model joint by joint, then one C++ task per Python task, with the same
// parameters. Each piece below is the C++ twin of one Python function and says which; the
// Python code holds the derivations, the tests (tests/test_compiled.py) check that the two
// give the same terms and torques. The buffers of the common path (model terms, task terms,
// costs, the QP's matrices and solver) are kept across steps; the spectra of damped
// directions and a few small vectors are allocated when they are used.
//
// Status of a step (`Kernel.step`): 0 solved; anything else (a non-finite state or term, a
// QP that did not solve, a non-finite solution) is reported to Python, which runs that step
// through the Python path, with its retries, diagnosis and safe torque.

#include "dynamics.hpp"
#include "proxqp.hpp"

#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>

#include <Eigen/Dense>


#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <functional>
#include <optional>
#include <vector>

namespace py = pybind11;

namespace wbc {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;
using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Clock = std::chrono::steady_clock;

constexpr double kInf = std::numeric_limits<double>::infinity();

enum Status : int {
  kSolved = 0,
  kNonFiniteState = 1,
  kNonFiniteTerm = 2,
  kQPFailed = 3,
  kNonFiniteSolution = 4,
};

inline double micros(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::micro>(b - a).count();
}

inline pinocchio::SE3 se3(const Mat4& T) {
  return pinocchio::SE3(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
}

// --------------------------------------------------------------------------- the model
// wbc.model.RobotModel.update and its frame accessors (world-aligned: LOCAL_WORLD_ALIGNED).
struct FrameSlot {
  pinocchio::FrameIndex id;
  Mat J;             // 6 x nv
  Eigen::Matrix<double, 6, 1> velocity, drift;
  long stamp = -1;   // update count at which J, velocity and drift were computed
};

struct Robot {
  pinocchio::Model model;
  std::unique_ptr<pinocchio::Data> data;
  std::unique_ptr<pinocchio::Data> minv_data;  // M⁻¹'s own (dynamics::inverse_inertia)
  std::vector<int> actuated;  // velocity index of each actuator
  Vec tau_min, tau_max;
  Mat M, Minv;
  Vec h;
  Vec bias;  // h + Σ Jᵀ F of commanded wrenches (wbc.tasks.base.TaskContext.bias)
  long updates = 0;
  long minv_stamp = -1;
  std::vector<FrameSlot> frames;
  std::vector<int> unactuated;  // the base rows of the equation of motion
  bool need_com = false;        // a CoM task reads J̇_com v (data.acom)

  void finalize() {
    data = dynamics::make_data(model);
    minv_data = dynamics::make_data(model);
    M = Mat::Zero(model.nv, model.nv);
    Minv = Mat::Zero(model.nv, model.nv);
    h = Vec::Zero(model.nv);
    bias = Vec::Zero(model.nv);
  }

  int na() const { return static_cast<int>(actuated.size()); }

  // RobotModel.update: one computeAllTerms pass, which also leaves the drift accelerations
  // (v̇ = 0) in data.a; the CoM drift J̇_com v from those (no second kinematics pass)
  void update(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& v) {
    dynamics::update(model, *data, q, v, need_com);
    M = data->M.selfadjointView<Eigen::Upper>();  // Pinocchio fills the upper triangle
    h = data->nle;
    bias = h;  // the tasks' commanded wrenches are added by the step (Task::add_generalized_force)
    ++updates;
  }

  const Mat& M_inv(const Eigen::Ref<const Vec>& q) {
    if (minv_stamp != updates) {
      dynamics::inverse_inertia(model, *minv_data, q);
      Minv = minv_data->Minv.selfadjointView<Eigen::Upper>();
      minv_stamp = updates;
    }
    return Minv;
  }

  FrameSlot& frame(int slot) {
    FrameSlot& f = frames[slot];
    if (f.stamp != updates) {
      dynamics::frame_terms(model, *data, f.id, f.J, f.velocity, f.drift);
      f.stamp = updates;
    }
    return f;
  }
};

// --------------------------------------------------------------------------- terms, tasks
// wbc.tasks.base.LinearTerm: l <= A x <= u, or A x = b (lower = upper = b).
struct Term {
  Mat A;
  Vec lower, upper;
  bool equality = true;

  bool finite() const {
    if (!A.allFinite()) return false;
    if (equality) return lower.allFinite();
    return !(lower.array().isNaN().any() || upper.array().isNaN().any());
  }
};

struct Contacts;

// the sizes a task's buffers need, known once the model and every contact are in
struct Layout {
  int nv = 0, n = 0, na = 0;  // x = [v̇ (nv); f] has n entries; na actuators
  const pinocchio::Model& model;
  const Contacts& contacts;
};

struct StepContext {
  Robot& robot;
  const Eigen::Ref<const Vec>& q;
  const Eigen::Ref<const Vec>& v;
  double t, dt;
  Contacts& contacts;
};

// weight · ½‖A x − b‖²_W as (H, g) on the columns of x where A is not zero (its support):
// the full cost is H on the rows and columns `support`, g on the rows `support`, zero elsewhere
// (a posture task's A selects 32 of Talos' 62 columns, a foot wrench's 12)
struct Cost {
  std::vector<int> support;
  Mat H;
  Vec g;
  int damped = 0;
  // the hierarchical QP's factor form: A_s (A on the support), b and W (empty: identity);
  // with `damped` directions, the rows (on the support) the level freezes (`kept`) and the
  // damped rows handed down with their targets and μ² (base.TaskCost)
  Mat As, W, kept, damped_rows;
  Vec b, damped_b, damped_mu_sq;
};

struct Task {
  std::string name;
  int level = 1;
  double weight = 1.0;
  // Task.residual_metric == "kinematic": the Euclidean metric whatever the formulation's;
  // Task.angular_rows() and characteristic_length (base.length_scale; length 0: not applied)
  bool euclidean = false;
  std::vector<int> angular_rows;
  double length = 0.0;
  Term term;
  Cost cost;  // an equality task's cost in the weighted QP (buffers kept across steps)

  virtual ~Task() = default;
  virtual void setup(const Layout& layout) = 0;  // size the buffers (once, at finalize)
  virtual void compute(StepContext& ctx) = 0;
  virtual Term* second_term() { return nullptr; }  // a contact's friction cone
  // Task.generalized_force: add the task's τ_F = Jᵀ F to robot.bias, before any task computes
  virtual void add_generalized_force(StepContext&) {}
  // the task's gains (k_p, k_d per row of its reference) changed from Python; a task without
  // gains refuses
  virtual void set_gains(const Vec& kp, const Vec& kd) {
    throw std::invalid_argument("task " + name + " has no gains");
  }
  // Task.joint_space: its rows select joint accelerations (a posture; the analytic OSC's
  // lowest level enters it as Nᵀ (M v̇* + h))
  virtual bool joint_space() const { return false; }
};

// a gain vector of the size of the one it replaces (the task's own message otherwise)
inline void check_gain(const std::string& task, const char* what, const Vec& now,
                       Eigen::Index size) {
  if (now.size() != size)
    throw std::invalid_argument("task " + task + ": " + what + " needs " +
                                std::to_string(size) + " values, got " +
                                std::to_string(now.size()));
}

// rank of a column-pivoted QR: |R_ii| > 1e-9 max(|R_00|, 1) (wbc.linalg.null_space)
inline int pivoted_qr_rank(const Eigen::ColPivHouseholderQR<Mat>& qr) {
  const auto R = qr.matrixQR().diagonal().cwiseAbs();
  const double cut = 1e-9 * std::max(R.size() ? R[0] : 0.0, 1.0);
  int rank = 0;
  for (Eigen::Index i = 0; i < R.size(); ++i) rank += R[i] > cut;
  return rank;
}

// ---- contacts: wbc.tasks.contact. Their state (active, the normal-force bounds of a release or
// touchdown ramp) is PointContactTask.update_state's, run in Python and written before a step
// that changes it (`Kernel.set_contact_state`).
constexpr double kZeroRowTolerance = 1e-12;

struct ContactSite {
  std::string name;      // its task's
  int slot = 0;          // frame slot of the site
  int parent = 0;        // joint carrying it: contacts on one body form a group
  int force_col = 0;     // first of its 3 force columns in x
  double kc = 10.0;
  Eigen::Matrix<double, 3, 1> rhs;  // its rows of the group's consistent right-hand side
  bool active = true;  // inactive: no acceleration rows, f = 0 (all three axes pinned)
  std::array<bool, 3> zero{false, false, false};  // axes pinned: J row ≡ 0, or inactive
  int movable = 3;
};

// The point contacts on one rigid body (a foot's corners, heel and toe).
struct ContactGroup {
  std::vector<int> members;  // site indices, in task order
  Mat Jg, Qr;                // the movable rows of the members' J; a basis of range(J_g)
  Vec bg;
  Term term;  // the members' acceleration rows for the QP: Q_rᵀ J_g v̇ = Q_rᵀ b_g, then f = 0
              // on the pinned axes (used instead of the members' own rows when > 1 member)
};

// PointContactTask.consistent_rhs for every group, once per step: b_g = −J̇ v − K_c J v of the
// group's movable rows, projected onto range(J_g); a group of one keeps its b. The basis Q_r
// of range(J_g) comes from a column-pivoted QR of J_g (rank: |R_ii| > 1e-9 max(|R_00|, 1)),
// the same projector Q_r Q_rᵀ = U_r U_rᵀ as the Python path's SVD, in 8 instead of 12 µs for
// a 12 × 38 foot. In the QP the group's rows are Q_rᵀ J_g v̇ = Q_rᵀ b_g: rank(J_g) rows with
// the same solutions as the 3k stacked rows (b_g ∈ range(J_g) after the projection), so the
// solver gets full-rank equalities (18 instead of 30 rows on Talos).
struct Contacts {
  std::vector<ContactSite> sites;
  std::vector<ContactGroup> groups;
  std::vector<int> group_of;  // site → group
  int n = 0;                  // columns of x
  Eigen::ColPivHouseholderQR<Mat> qr;

  void update(Robot& robot, const Eigen::Ref<const Vec>& v) {
    const int nv = robot.model.nv;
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
};

// PointContactTask.acceleration_term and cone_term: J_c v̇ = b_c on the movable axes (f = 0
// along the others), and fz_min ≤ f_z ≤ fz_max, (±t_i − μ' n)ᵀ f ≤ 0 (n = z, t = x, y).
struct PointContactTask : Task {
  int site = 0;
  double mu = 1.0, fz_min = 0.0, fz_max = 1e4;
  bool active = true;
  Term cone;

  // PointContactTask.update_state's outcome: an inactive contact's cone rows keep their place
  // in the QP with infinite bounds (never active), as if dropped (the Python path drops them)
  void set_state(Contacts& contacts, bool is_active, double lower, double upper) {
    active = contacts.sites[site].active = is_active;
    fz_min = lower;
    fz_max = upper;
    cone_bounds();
  }

  // friction_rows_bounds: fz_min ≤ f_z ≤ fz_max, the four faces ≤ 0
  void cone_bounds() {
    cone.lower.setConstant(5, -kInf);
    cone.upper.setConstant(5, active ? 0.0 : kInf);
    if (active) {
      cone.lower[0] = fz_min;
      cone.upper[0] = fz_max;
    }
  }

  void setup(const Layout& layout) override {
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

  void compute(StepContext& ctx) override;
  Term* second_term() override { return active ? &cone : nullptr; }
};


// --- references evaluated in C++ (the others are sampled by their Python objects)
// wbc.references.min_jerk: s, ṡ, s̈ of the minimum-jerk profile from 0 to 1 over
// [t0, t0 + duration]: s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − t0)/duration clipped to [0, 1]
struct MinJerk {
  double s = 0.0, ds = 0.0, dds = 0.0;
};
inline MinJerk min_jerk(double t, double t0, double duration) {
  if (duration <= 0.0) return {t >= t0 ? 1.0 : 0.0, 0.0, 0.0};
  const double tau = (t - t0) / duration;
  if (tau <= 0.0) return {};
  if (tau >= 1.0) return {1.0, 0.0, 0.0};
  return {std::pow(tau, 3) * (10.0 - 15.0 * tau + 6.0 * (tau * tau)),
          30.0 * (tau * tau) * ((1.0 - tau) * (1.0 - tau)) / duration,
          60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (duration * duration)};
}

// wbc.references.Waypoints: timed points (t_k, x_k) joined by minimum-jerk segments, x_0
// before t_0, the last point after the last time; `points` holds x_k as columns
struct Waypoints {
  std::vector<double> times;
  Mat points;

  // Waypoints.segment: the segment k → k+1 holding t, and its s, ṡ, s̈
  int segment(double t, MinJerk& mj) const {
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

  // Waypoints.sample: x = x_k + s Δ, ẋ = ṡ Δ, ẍ = s̈ Δ with Δ = x_{k+1} − x_k
  void sample(double t, Vec3& x, Vec3& dx, Vec3& ddx) const {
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
};

// wbc.references.OrientationWaypoints: R(t) = R_k exp(s [θu_k]×), ω = R_k θu_k ṡ,
// α = R_k θu_k s̈ with θu_k = log(R_kᵀ R_{k+1}) (computed in Python, `logs`)
struct OrientationWaypoints {
  Waypoints timing;  // its times (no points)
  std::vector<Mat3> rotations;
  std::vector<Vec3> logs;

  void sample(double t, Mat3& R, Vec3& w, Vec3& a) const {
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
};

// wbc.tasks.frame.FrameTask.compute, world task axes:
//   A = J[rows] (v̇ columns), b = (ẍ_d + K_d (ẋ_d − ẋ) + K_p e − J̇ v + ν)[rows],
//   e = (p_d − p; log3(R_d Rᵀ)), ν the integral term (FrameTask.advance_integral, K_i > 0).
// With `gate_sites` it is wbc.tasks.swing.SwingFootTask: rows of zeros (0 · x = 0) while any
// of those contacts is active.
struct FrameTask : Task {
  int slot = 0;
  bool linear = true, angular = true;  // the components, in this order
  std::vector<int> rows;               // selected rows of the stacked components (mask)
  Vec kp, kd;                          // 3 per component

  void set_gains(const Vec& kp_new, const Vec& kd_new) override {
    check_gain(name, "kp", kp_new, kp.size());
    check_gain(name, "kd", kd_new, kd.size());
    kp = kp_new;
    kd = kd_new;
  }
  // position reference: 0 set point (p_set), 1 circle (wbc.references.Circle), 2 a sample
  // (p_set, dp_set, ddp_set) that Python writes before each step, 3 waypoints (position_wp)
  int position_kind = 0;
  Waypoints position_wp;
  Vec3 p_set = Vec3::Zero(), dp_set = Vec3::Zero(), ddp_set = Vec3::Zero();
  Vec3 center = Vec3::Zero();
  double radius = 0.0, omega = 0.0, phase = 0.0;
  int e1 = 0, e2 = 2;
  // orientation reference (R_d, ω_d, α_d): fixed, or a sample written before each step, or
  // (orientation_waypoints) evaluated at each step
  Mat3 R_ref = Mat3::Identity();
  Vec3 w_ref = Vec3::Zero(), a_ref = Vec3::Zero();
  bool orientation_waypoints = false;
  OrientationWaypoints orientation_wp;
  Vec err, derr, ff, drift, b6;
  Mat J6;
  std::vector<int> gate_sites;  // a swing foot's contacts
  // the integral action: ν_k = clip(ν_{k−1} + K_i e_k Δt, ±ν_max) on the mask, once per t
  bool integrating = false;
  Vec ki, ki_limit, integral;
  double integral_t = std::numeric_limits<double>::quiet_NaN();  // t of the last advance
  std::vector<char> in_mask;

  void setup(const Layout& layout) override {
    const int size = 3 * (int(linear) + int(angular));
    in_mask.assign(size, 0);
    for (int r : rows) in_mask[r] = 1;
    if (integral.size() != size) integral = Vec::Zero(size);
    err = derr = ff = drift = b6 = Vec::Zero(size);
    J6 = Mat::Zero(size, layout.nv);
    term.A = Mat::Zero(rows.size(), layout.n);
    term.lower = term.upper = Vec::Zero(rows.size());
    term.equality = true;
  }

  // FrameTask.reference_errors and the stacked J, J̇ v of the components (world axes):
  // err = e, derr = ė, ff = ẍ_d, drift = J̇ v, J6 = J
  void reference_errors(StepContext& ctx) {
    FrameSlot& f = ctx.robot.frame(slot);
    const pinocchio::SE3& oMf = ctx.robot.data->oMf[f.id];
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
      err.segment<3>(0) = p - oMf.translation();
      derr.segment<3>(0) = dp - f.velocity.head<3>();
      ff.segment<3>(0) = ddp;
      drift.segment<3>(0) = f.drift.head<3>();
      J6.topRows<3>() = f.J.topRows<3>();
      k = 3;
    }
    if (angular) {
      if (orientation_waypoints) orientation_wp.sample(ctx.t, R_ref, w_ref, a_ref);
      err.segment<3>(k) = pinocchio::log3(Mat3(R_ref * oMf.rotation().transpose()));
      derr.segment<3>(k) = w_ref - f.velocity.tail<3>();
      ff.segment<3>(k) = a_ref;
      drift.segment<3>(k) = f.drift.tail<3>();
      J6.middleRows<3>(k) = f.J.bottomRows<3>();
    }
  }

  // FrameTask.advance_integral (world task axes: e_t = e)
  void advance_integral(double t, double dt) {
    if (t == integral_t) return;
    integral_t = t;
    for (Eigen::Index i = 0; i < integral.size(); ++i)
      integral[i] = in_mask[i] ? std::clamp(integral[i] + ki[i] * err[i] * dt, -ki_limit[i],
                                            ki_limit[i])
                               : 0.0;
  }

  void compute(StepContext& ctx) override {
    reference_errors(ctx);
    b6 = ff + kd.cwiseProduct(derr) + kp.cwiseProduct(err) - drift;
    if (integrating) {
      advance_integral(ctx.t, ctx.dt);
      b6 += integral;
    }
    const int nv = ctx.robot.model.nv;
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
};

// np.sign (0 for 0; NaN, which no caller compares, as 0)
inline double sign_of(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

// wbc.tasks.force.ForceTask, world task axes (R_t = I), with the wrist F/T sensor's feedback or
// none (open loop). Per step, `add_generalized_force` (ForceTask.generalized_force):
//   F_m = measured_wrench (NaN without a sensor), _switch (contact / release thresholds),
//   F_d = desired_wrench (minimum-jerk ramp from the force at the switch),
//   F_cmd = clip(F_d − D ẋ + K_P e + I, ±F_max) on the force axes, e = F_d − F_m,
//   İ = K_I e unless saturated, |I| ≤ I_max, and c F_m added on the motion axes;
//   bias += Jᵀ F_cmd.
// Then `compute` (ForceTask.compute): the frame_pose rows on Ω_m = motion_axes ∧ ¬in_force and
// zero-acceleration rows J v̇ = −J̇ v on the axes in force control, in axis order (the row count
// changes with the mode; term.A is re-sized only then).
//
// The state of ForceTask.reset lives in `state`: the Python task's attributes of the same names
// are NumPy views of it (wbc/compiled/__init__.py). A step the kernel does not solve restores it
// as it was before the step (Kernel::step), so that the Python path runs that step from there.
struct ForceTask : FrameTask {
  using Vec6 = Eigen::Matrix<double, 6, 1>;
  using Mask6 = Eigen::Array<bool, 6, 1>;
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  struct State {
    Mask6 in_force = Mask6::Zero();
    Vec6 integral = Vec6::Zero(), switch_time = Vec6::Zero(), switch_force = Vec6::Zero();
    Vec6 desired = Vec6::Zero(), commanded = Vec6::Zero(), measured = Vec6::Zero();
    // the momentum observer's (feedback: observer; MomentumObserver.reset's attributes, nv
    // each; started as 0 / 1)
    Vec obs_started, obs_integral, obs_r, obs_p0, obs_state_term;
  };
  struct Switch {  // an entry of ForceTask.switch_log
    double t;
    int axis;
    bool to_force;
  };

  Mask6 force_axes = Mask6::Zero(), motion_axes = Mask6::Ones();
  Vec6 force_kp = Vec6::Zero(), force_ki = Vec6::Zero(), damping = Vec6::Zero();
  Vec6 integral_limit = Vec6::Zero(), force_limit = Vec6::Zero();
  double motion_compensation = 0.0;
  int sensor_slot = -1;  // frame slot of the F/T sensor's site; -1: no F/T feedback
  // feedback: observer (wbc.estimation.MomentumObserver on the joint torque readings)
  bool observer = false;
  Vec observer_gain;  // K_O [1/s] per joint
  Vec joint_torques;  // τ measured over the last period (nv, 0 on unactuated rows), from Python
  std::unique_ptr<pinocchio::Data> observer_data;  // the observer's own Data, as in Python
  Vec p_, JR_;
  bool torque_sensor = false;
  double tool_mass = 0.0;
  Vec3 tool_com = Vec3::Zero();
  bool switching = false;  // a contact_threshold is given
  double contact_threshold = 0.0, release_threshold = 0.0, ramp_time = 0.5;
  // written by Python before each step: the wrench reference's sample (task-frame axes) and
  // the sensor readings (f_s; m_s) in site axes
  Vec6 reference = Vec6::Zero(), reading = Vec6::Zero();
  State state, saved;
  Mask6 mask = Mask6::Ones();  // ForceTask._update_mask: motion_axes ∧ ¬in_force
  std::array<Switch, 6> switches{};  // the mode switches of the last evaluation
  int n_switches = 0;
  int n_cols = 0;  // columns of x (the term's)

  void setup(const Layout& layout) override {
    linear = angular = true;
    rows = {0, 1, 2, 3, 4, 5};  // re-selected by compute
    FrameTask::setup(layout);
    n_cols = layout.n;
    if (observer) observer_data = dynamics::make_data(layout.model);
  }

  bool feedback() const { return sensor_slot >= 0 || observer; }

  // MomentumObserver.update at (q, v) with the torques τ of the period that just ended:
  //   integral += (τ + Cᵀ v − g + r)|previous · dt,   r = K_O (M v − p0 − integral),
  // then ForceTask._observer_wrench: F_m = −(J Jᵀ + λ² I)⁻¹ J r (λ = 1e-3, world axes = task
  // axes here), the robot's wrench on its environment
  void observe(StepContext& ctx, const FrameSlot& f) {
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
    Eigen::Matrix<double, 6, 6> JJt = f.J * f.J.transpose();
    JJt.diagonal().array() += 1e-6;  // λ² (wrench_from_joint_torque's damping 1e-3)
    JR_.noalias() = f.J * s.obs_r;
    s.measured = -JJt.partialPivLu().solve(Vec6(JR_));
  }

  // ForceTask.measured_wrench: the robot's wrench on its environment about the frame's origin,
  //   f = R_s f_s + m_tool g,   m = R_s m_s + (R_s r) × (m_tool g) + (p_s − p) × f
  void measure(const Robot& robot, const Vec3& p) {
    if (sensor_slot < 0) {
      state.measured.setConstant(kNaN);
      return;
    }
    const pinocchio::SE3& oMs = robot.data->oMf[robot.frames[sensor_slot].id];
    const Vec3 weight = tool_mass * Vec3(0.0, 0.0, -9.81);  // force.GRAVITY
    const Vec3 f = oMs.rotation() * reading.head<3>() + weight;
    Vec3 m = Vec3::Zero();
    if (torque_sensor)
      m = oMs.rotation() * reading.tail<3>() + (oMs.rotation() * tool_com).cross(weight);
    m += (oMs.translation() - p).cross(f);
    state.measured << f, m;
  }

  // ForceTask._switch: an approaching axis switches to force control when the measured force,
  // signed like the reference, reaches F_c; a force axis back to motion once the ramp is over
  // and |reference| < release_threshold. The integral restarts from 0 either way.
  void switch_modes(double t) {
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

  void add_generalized_force(StepContext& ctx) override {
    Robot& robot = ctx.robot;
    const FrameSlot& f = robot.frame(slot);
    State& s = state;
    if (observer) observe(ctx, f);
    else measure(robot, robot.data->oMf[f.id].translation());
    switch_modes(ctx.t);
    mask = motion_axes && !s.in_force;
    // desired_wrench
    Vec6 F_d = reference;
    for (int i = 0; i < 6; ++i)
      if (s.in_force[i] && std::isfinite(s.switch_time[i]) && ramp_time > 0.0)
        F_d[i] = s.switch_force[i] +
                 min_jerk(ctx.t, s.switch_time[i], ramp_time).s * (reference[i] - s.switch_force[i]);
    // generalized_force (the twist in task axes is the world twist: R_t = I)
    Vec6 command = F_d - damping.cwiseProduct(f.velocity);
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
    // τ_F = Jᵀ F_cmd (world axes, about the frame's origin); nothing when F_cmd = 0
    if ((command.array() != 0.0).any()) robot.bias.noalias() += f.J.transpose() * command;
  }

  void compute(StepContext& ctx) override {
    reference_errors(ctx);
    b6 = ff + kd.cwiseProduct(derr) + kp.cwiseProduct(err);  // ẍ* (frame_pose law)
    rows.clear();
    for (int i = 0; i < 6; ++i)
      if (mask[i] || state.in_force[i]) rows.push_back(i);
    const int m = int(rows.size()), nv = ctx.robot.model.nv;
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
};

// Kernel::step's hold on the force tasks' state: as it was before the step, unless the step
// solves (`keep`)
struct ForceStateGuard {
  const std::vector<ForceTask*>& tasks;
  bool keep = false;

  explicit ForceStateGuard(const std::vector<ForceTask*>& force_tasks) : tasks(force_tasks) {
    for (ForceTask* f : tasks) f->saved = f->state;
  }
  ~ForceStateGuard() {
    if (!keep)
      for (ForceTask* f : tasks) f->state = f->saved;
  }
};

// A = the rows of the identity that select v̇_j, j ∈ v_idx (posture, joint limits)
inline void select_velocities(Term& term, const std::vector<int>& v_idx, int n, bool equality) {
  const int rows = static_cast<int>(v_idx.size());
  term.A = Mat::Zero(rows, n);
  for (int i = 0; i < rows; ++i) term.A(i, v_idx[i]) = 1.0;
  term.lower = term.upper = Vec::Zero(rows);
  term.equality = equality;
}

// wbc.tasks.posture.PostureTask.compute:
//   S v̇ = q̈_d + K_d (q̇_d − q̇) + K_p (q_d − q) on the actuated joints.
struct PostureTask : Task {
  std::vector<int> q_idx, v_idx;
  Vec kp, kd, target, velocity, acceleration;  // the reference's sample

  void set_gains(const Vec& kp_new, const Vec& kd_new) override {
    check_gain(name, "kp", kp_new, kp.size());
    check_gain(name, "kd", kd_new, kd.size());
    kp = kp_new;
    kd = kd_new;
  }

  void setup(const Layout& layout) override { select_velocities(term, v_idx, layout.n, true); }
  bool joint_space() const override { return true; }

  void compute(StepContext& ctx) override {
    for (std::size_t i = 0; i < v_idx.size(); ++i) {
      const double e = target[i] - ctx.q[q_idx[i]];
      term.lower[i] = acceleration[i] + kd[i] * (velocity[i] - ctx.v[v_idx[i]]) + kp[i] * e;
    }
    term.upper = term.lower;
  }
};

// wbc.tasks.limit_margin.LimitMarginTask.compute: per actuated joint i the rows
// a_vel (v̇ − t_vel) and a_pos (v̇ − t_pos) (velocity rows first), with the smooth activation
// σ(u) = u² (3 − 2u) of u clipped to [0, 1]; v_max, margin = inf and low, high = ∓inf where a
// joint has no limit (no row then: a = 0)
struct LimitMarginTask : Task {
  std::vector<int> q_idx, v_idx;
  Vec v_max, low, high, margin;
  double start = 0.6, velocity_gain = 20.0, position_kp = 100.0, position_kd = 20.0;

  static double activation(double u) {
    u = std::min(std::max(u, 0.0), 1.0);
    return u * u * (3.0 - 2.0 * u);
  }

  void setup(const Layout& layout) override {
    const int na = int(v_idx.size());
    term.A = Mat::Zero(2 * na, layout.n);
    term.lower = term.upper = Vec::Zero(2 * na);
    term.equality = true;
  }

  void compute(StepContext& ctx) override {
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
};

// wbc.tasks.joint_limits.ViableBounds (Del Prete 2018), entry by entry in the same order.
struct JointLimitsTask : Task {
  std::vector<int> q_idx, v_idx;
  Vec q_min, q_max, dq_max, ddq_max;

  void setup(const Layout& layout) override { select_velocities(term, v_idx, layout.n, false); }

  // the largest q̈ after which the joint can still brake with a before `limit`
  static double viable(double q, double dq, double limit, double a_dt2, double dt,
                       double dt2, double neg_a) {
    const double disc = a_dt2 * (a_dt2 - 4.0 * dq * dt + 8.0 * (limit - q));
    const double root =
        (-(2.0 * dq * dt + a_dt2) + std::sqrt(std::max(disc, 0.0))) / (2.0 * dt2);
    return disc >= 0.0 ? root : neg_a;
  }

  void compute(StepContext& ctx) override {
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
};

// wbc.tasks.torque_limits.TorqueLimitsTask.compute:
//   s τ_min − bias ≤ S (M v̇ − J_cᵀ f) ≤ s τ_max − bias (actuated rows; bias = h + Σ Jᵀ F).
struct TorqueLimitsTask : Task {
  double scale = 1.0;

  void setup(const Layout& layout) override {
    term.A = Mat::Zero(layout.na, layout.n);
    term.lower = term.upper = Vec::Zero(layout.na);
    term.equality = false;
  }

  void compute(StepContext& ctx) override;
};

// wbc.tasks.com.CoMTask.compute: J_com v̇ = (c̈_d + K_d (ċ_d − ċ) + K_p (c_d − c) − J̇_com v)[mask]
struct CoMTask : Task {
  std::vector<int> rows;
  Vec3 kp, kd;

  void set_gains(const Vec& kp_new, const Vec& kd_new) override {
    check_gain(name, "kp", kp_new, 3);
    check_gain(name, "kd", kd_new, 3);
    kp = kp_new;
    kd = kd_new;
  }
  // reference: 0 set point (offset), 1 Sinusoid (offset + amplitude sin(ω t + phase)), 2 a
  // sample (offset, d_offset, dd_offset) written before each step, 3 waypoints (waypoints)
  int kind = 0;
  Waypoints waypoints;
  Vec3 offset = Vec3::Zero(), amplitude = Vec3::Zero(), omega = Vec3::Zero(),
       phase = Vec3::Zero(), d_offset = Vec3::Zero(), dd_offset = Vec3::Zero();

  void setup(const Layout& layout) override {
    term.A = Mat::Zero(rows.size(), layout.n);
    term.lower = term.upper = Vec::Zero(rows.size());
    term.equality = true;
  }

  void compute(StepContext& ctx) override {
    const auto& data = *ctx.robot.data;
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
        ddc + kd.cwiseProduct(dc - data.vcom[0]) + kp.cwiseProduct(c - data.com[0]);
    const Vec3 b = acc - data.acom[0];
    const int nv = ctx.robot.model.nv;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      term.A.row(i).head(nv) = data.Jcom.row(rows[i]);
      term.lower[i] = b[rows[i]];
    }
    term.upper = term.lower;
  }
};

// wbc.tasks.contact_wrench.ContactWrenchTask: Σ_i (f_i; (p_i − p_o) × f_i) = 0
struct ContactWrenchTask : Task {
  int slot = 0;               // the frame o
  std::vector<int> sites;     // contact sites (indices into Contacts)

  void setup(const Layout& layout) override {
    term.A = Mat::Zero(6, layout.n);
    for (int i : sites) term.A.block<3, 3>(0, layout.contacts.sites[i].force_col).setIdentity();
    term.lower = term.upper = Vec::Zero(6);
    term.equality = true;
  }

  void compute(StepContext& ctx) override {
    const Vec3 p_o = ctx.robot.data->oMf[ctx.robot.frames[slot].id].translation();
    for (int i : sites) {
      const ContactSite& c = ctx.contacts.sites[i];
      if (!c.active) {  // an inactive contact contributes nothing
        term.A.block<6, 3>(0, c.force_col).setZero();
        continue;
      }
      term.A.block<3, 3>(0, c.force_col).setIdentity();
      const Vec3 r = ctx.robot.data->oMf[ctx.robot.frames[c.slot].id].translation() - p_o;
      auto S = term.A.block<3, 3>(3, c.force_col);  // [r]×
      S << 0.0, -r[2], r[1], r[2], 0.0, -r[0], -r[1], r[0], 0.0;
    }
  }
};



// wbc.tasks.momentum.AngularMomentumTask.compute (its own Data, as the Python task's):
//   (A_G v̇)_ang = (k̇_d + K_p (k_d − k_G) − (Ȧ_G v)_ang)[mask], k_G = (A_G v)_ang
struct AngularMomentumTask : Task {
  std::vector<int> rows;
  Vec3 kp, value = Vec3::Zero(), rate = Vec3::Zero();  // reference k_d and k̇_d

  void set_gains(const Vec& kp_new, const Vec& kd_new) override {  // k_p only
    check_gain(name, "kp", kp_new, 3);
    check_gain(name, "kd", kd_new, 0);
    kp = kp_new;
  }
  std::unique_ptr<pinocchio::Data> data;

  void setup(const Layout& layout) override {
    data = dynamics::make_data(layout.model);
    term.A = Mat::Zero(rows.size(), layout.n);
    term.lower = term.upper = Vec::Zero(rows.size());
    term.equality = true;
  }

  void compute(StepContext& ctx) override {
    dynamics::centroidal_map_rate(ctx.robot.model, *data, ctx.q, ctx.v);
    const Vec h = data->Ag * ctx.v;
    const Vec dh = data->dAg * ctx.v;
    const int nv = ctx.robot.model.nv;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const int r = rows[i];
      const double kdot = rate[r] + kp[r] * (value[r] - h[3 + r]);
      term.A.row(i).head(nv) = data->Ag.row(3 + r);
      term.lower[i] = kdot - dh[3 + r];
    }
    term.upper = term.lower;
  }
};

// a term computed in Python: one that depends on the contacts' state only (contact_force_share,
// regularization: written again when a contact's state changes), or a Python-defined task's
// (written before every step)
struct ConstantTask : Task {
  void setup(const Layout& layout) override {
    if (term.A.cols() != layout.n)
      throw std::invalid_argument("task " + name + ": its term has " +
                                  std::to_string(term.A.cols()) + " columns, x has " +
                                  std::to_string(layout.n));
  }
  void compute(StepContext&) override {}
};

// constraints.base_dynamics: [M_u  −J_{c,u}ᵀ] x = −bias_u on the unactuated rows u
struct BaseDynamics {
  Term term;

  void setup(int nu, int n) {
    term.A = Mat::Zero(nu, n);
    term.lower = term.upper = Vec::Zero(nu);
    term.equality = true;
  }

  void compute(Robot& r, const Contacts& contacts) {
    const int nv = r.model.nv;
    for (std::size_t i = 0; i < r.unactuated.size(); ++i) {
      const int u = r.unactuated[i];
      term.A.row(i).head(nv) = r.M.row(u);
      for (const ContactSite& c : contacts.sites)
        term.A.block<1, 3>(i, c.force_col) = -r.frames[c.slot].J.block<3, 1>(0, u).transpose();
      term.lower[i] = -r.bias[u];
    }
    term.upper = term.lower;
  }
};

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

inline void sym_eig(const Mat& S, Vec& w, Mat& V) {  // base._eigh (ascending, clipped at 0)
  Eigen::SelfAdjointEigenSolver<Mat> es(0.5 * (S + S.transpose()));
  if (es.info() != Eigen::Success) throw std::runtime_error("eigendecomposition failed");
  w = es.eigenvalues().cwiseMax(0.0);
  V = es.eigenvectors();
}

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
              const Vec& l, const Vec& u) {
    const int m = int(A.rows()), n = int(A.cols());
    const bool keep = int(dep.size()) == m && int(dep.size() + fr.size()) == n &&
                      factor(A) && lu_.rcond() >= kKeepSplit * chosen_rcond_;
    split_changed = !keep;
    if (!keep) {
      if (!choose(A) || !factor(A)) {
        dep.clear();
        return false;
      }
      chosen_rcond_ = lu_.rcond();
    }
    const int k = n - m;
    D_ = lu_.solve(A(Eigen::all, fr));
    xd0_ = lu_.solve(b);
    // the objective
    Hdf_ = H(dep, fr);
    T_ = H(dep, dep) * D_;
    T_ -= Hdf_;
    Hr = H(fr, fr);
    Hr.noalias() -= Hdf_.transpose() * D_;
    Hr.noalias() += D_.transpose() * T_;
    Hr = 0.5 * (Hr + Hr.transpose()).eval();
    hx_ = g;
    hx_.noalias() += H(Eigen::all, dep) * xd0_;
    gr = hx_(fr);
    gr.noalias() -= D_.transpose() * hx_(dep);
    // scaled again to max |Hr_ii| = 1 (as QPSolver.solve scales H): the eliminated directions
    // were the stiff ones (Talos: max |Hr_ii| ~ 3e-3), and the solver's absolute tolerance is
    // meant for a unit-scaled objective (unscaled, its x was 1e-2 from the exact solution)
    const double scale = Hr.size() ? Hr.diagonal().cwiseAbs().maxCoeff() : 1.0;
    if (!std::isfinite(scale)) return false;
    if (scale > 0.0) {
      Hr /= scale;
      gr /= scale;
    }
    // the inequalities, row by row: most rows (friction cones, bounds) touch few of d
    const int n_in = int(C.rows());
    Cr.resize(n_in, k);
    lr.resize(n_in);
    ur.resize(n_in);
    for (int r = 0; r < n_in; ++r) {
      Cr.row(r) = C(r, fr);
      double cx = 0.0;
      for (int j = 0; j < m; ++j) {
        const double c = C(r, dep[j]);
        if (c != 0.0) {
          Cr.row(r).noalias() -= c * D_.row(j);
          cx += c * xd0_[j];
        }
      }
      lr[r] = l[r] - cx;
      ur[r] = u[r] - cx;
    }
    A0.resize(0, k);
    b0.resize(0);
    return true;
  }

  // x = x₀ + Z y
  void recover(const Vec& y, Vec& x) const {
    x.resize(int(dep.size() + fr.size()));
    x(fr) = y;
    x(dep) = xd0_ - D_ * y;
  }

 private:
  Eigen::ColPivHouseholderQR<Mat> qr_;
  Eigen::PartialPivLU<Mat> lu_;
  double chosen_rcond_ = 0.0;
  RowMat D_;
  Mat Hdf_, T_;
  Vec xd0_, hx_;

  bool choose(const Mat& A) {  // d: the first m pivots of A_e's column-pivoted QR
    const int m = int(A.rows()), n = int(A.cols());
    qr_.setThreshold(kRankThreshold);
    qr_.compute(A);
    if (qr_.rank() < m) return false;
    const auto& perm = qr_.colsPermutation().indices();
    dep.assign(perm.data(), perm.data() + m);
    std::sort(dep.begin(), dep.end());
    fr.clear();
    for (int j = 0, i = 0; j < n; ++j) {
      if (i < m && dep[i] == j) ++i;
      else fr.push_back(j);
    }
    return true;
  }

  bool factor(const Mat& A) {
    lu_.compute(A(Eigen::all, dep));
    return lu_.rcond() > kMinRcond;
  }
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
  int failed_level = 0;      // the hierarchy's level (1, 2, …) whose QP was not solved, else 0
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

// wbc.formulations.osc.AnalyticOSC (osc.cpp), for a fixed base without contacts (x = v̇). With
// the equality tasks of each level stacked into (J_k, b_k), level 0 (the hard tasks) first,
// from τ = 0, N = I:
//   v̇_p = M⁻¹ (τ − h),  J_p = J_k N,  F = Λ (b_k − J_k v̇_p),  τ += J_pᵀ F,  N −= M⁻¹ J_pᵀ Λ J_p,
//   Λ = (J_p M⁻¹ J_pᵀ + d² I)⁻¹, or U diag(1 / (σ_i² + d² + μ_i²)) Uᵀ where the singularity
//   damping acts (Spectrum, dynamic metric);
// a posture (Task::joint_space) at the lowest level enters last as τ += Nᵀ (M v̇* + h),
// v̇* = Aᵀ b (else τ += Nᵀ h), then τ += bias − h (the force tasks' τ_F). Inequality tasks are
// ignored (wbc.compiled reports them); the clipping to the actuator limits is Kernel::step's.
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

// --------------------------------------------------------------------------- the kernel
class Kernel {
 public:
  Kernel() = default;

  // ---- model (wbc.model.RobotModel's Pinocchio model, rebuilt joint by joint)
  int add_joint(const std::string& type, int parent, const Mat4& placement, const Vec3& axis,
                const std::string& name, double mass, const Vec3& lever, const Mat3& inertia);

  void set_dynamics(const Vec& armature, const Vec3& gravity);

  int add_frame(const std::string& name, int parent_joint, const Mat4& placement);

  void set_actuators(const std::vector<int>& v_idx, const Vec& tau_min, const Vec& tau_max);

  // ---- tasks, in the controller's order
  void add_frame_task(const std::string& name, int level, double weight, int slot, bool linear,
                      bool angular, const std::vector<int>& rows, const Vec& kp, const Vec& kd);

  void set_position_setpoint(int task, const Vec3& p);

  void set_position_circle(int task, const Vec3& center, double radius, int e1, int e2,
                           double frequency_hz, double phase);

  void set_orientation_fixed(int task, const Mat3& R);

  // a reference sampled in Python before the step (any Trajectory / OrientationTrajectory)
  void set_position_sample(int task, const Vec3& p, const Vec3& dp, const Vec3& ddp);

  void set_orientation_sample(int task, const Mat3& R, const Vec3& w, const Vec3& a);

  // waypoints (wbc.references.Waypoints / OrientationWaypoints), evaluated at each step
  static Waypoints waypoints(const std::vector<double>& times, const Mat& points);
  void set_position_waypoints(int task, const std::vector<double>& times, const Mat& points);
  void set_orientation_waypoints(int task, const std::vector<double>& times,
                                 const std::vector<Mat3>& rotations,
                                 const std::vector<Vec3>& logs);
  void set_com_waypoints(int task, const std::vector<double>& times, const Mat& points);

  void set_com_sample(int task, const Vec3& c, const Vec3& dc, const Vec3& ddc);

  void add_angular_momentum(const std::string& name, int level, double weight,
                            const std::vector<int>& rows, const Vec3& kp);

  void set_momentum_sample(int task, const Vec3& value, const Vec3& rate);

  void add_constant(const std::string& name, int level, double weight, const Mat& A,
                    const Vec& lower, const Vec& upper, bool equality);

  void add_posture(const std::string& name, int level, double weight,
                   const std::vector<int>& q_idx, const std::vector<int>& v_idx, const Vec& kp,
                   const Vec& kd, const Vec& target);

  void set_posture_sample(int task, const Vec& target, const Vec& velocity,
                          const Vec& acceleration);

  void add_limit_margin(const std::string& name, int level, double weight,
                        const std::vector<int>& q_idx, const std::vector<int>& v_idx,
                        const Vec& v_max, const Vec& low, const Vec& high, const Vec& margin,
                        double start, double velocity_gain, double position_kp,
                        double position_kd);

  void add_joint_limits(const std::string& name, int level, const std::vector<int>& q_idx,
                        const std::vector<int>& v_idx, const Vec& q_min, const Vec& q_max,
                        const Vec& dq_max, const Vec& ddq_max);

  void add_torque_limits(const std::string& name, int level, double scale);

  // a floating or planar base: the unactuated velocity indices (constraints.base_dynamics)
  void set_base(const std::vector<int>& unactuated) { robot_.unactuated = unactuated; }

  // a point contact at level 0 (active, nominal bounds until `set_contact_state`); its force
  // columns follow in the order of addition
  void add_point_contact(const std::string& name, int slot, int parent_joint, double kc,
                         double mu, double fz_min, double fz_max);

  void add_com(const std::string& name, int level, double weight, const std::vector<int>& rows,
               const Vec3& kp, const Vec3& kd);

  void set_com_reference(int task, int kind, const Vec3& offset, const Vec3& amplitude,
                         const Vec3& frequency_hz, const Vec3& phase);

  // a contact wrench task; its contacts are named with set_contact_wrench_contacts (they may
  // come later in the stack), before finalize
  void add_contact_wrench(const std::string& name, int level, double weight, int slot);
  void set_contact_wrench_contacts(int task, const std::vector<int>& contact_tasks);

  // a contact's state after PointContactTask.update_state (a release or touchdown ramp)
  void set_contact_state(int task, bool active, double fz_min, double fz_max);

  // a constant task's term again: its Python task's, after the contacts' state changed, or a
  // Python-defined task's at every step (whose number of rows may change)
  void set_constant(int task, const Mat& A, const Vec& lower, const Vec& upper, bool equality);
  // a task's gains or weight, set from Python (effective at the next step)
  void set_gains(int task, const Vec& kp, const Vec& kd);
  void set_weight(int task, double weight);

  // the task's own residual metric and characteristic length (base.task_metric, length_scale)
  void set_task_metric(int task, bool euclidean, const std::vector<int>& angular_rows,
                       double length);

  // a swing foot (SwingFootTask): the frame task's rows are zero while a contact is active
  void set_frame_gate(int task, const std::vector<int>& contact_tasks);

  // a frame task's integral action: K_i, ν_max (3 per component; all zero: off)
  void set_frame_integral(int task, const Vec& ki, const Vec& limit);

  // (ν, t of its last advance; NaN: none since the reset), as FrameTask.integral_term
  py::tuple frame_integral_state(int task);
  void set_frame_integral_state(int task, const Vec& integral, double t_last);

  // a force task (ForceTask): the frame_pose gains kp, kd and the force / motion axes; then
  // set_force_law, and set_force_sensor (feedback) and set_force_switching when used
  void add_force_task(const std::string& name, int level, double weight, int slot,
                      const Vec& kp, const Vec& kd, const std::vector<bool>& force_axes,
                      const std::vector<bool>& motion_axes);

  void set_force_law(int task, const Vec& force_kp, const Vec& force_ki, const Vec& damping,
                     const Vec& integral_limit, const Vec& force_limit,
                     double motion_compensation);

  void set_force_sensor(int task, int site_slot, bool torque_sensor, double tool_mass,
                        const Vec3& tool_com);

  // feedback: observer, gain K_O per joint (the state views come with force_views)
  void set_force_observer(int task, const Vec& gain);

  void set_force_switching(int task, double contact_threshold, double release_threshold,
                           double ramp_time);

  // writable NumPy views of a force task's state (ForceTask.reset's attributes) and inputs
  // (`reference`: the wrench reference's sample; `reading`: the F/T readings (f_s; m_s))
  py::dict force_views(int task, py::object self);

  // the mode switches of a force task's last evaluation, as ForceTask.switch_log's entries
  py::list force_switches(int task);

  void set_formulation(bool dynamic, double threshold, double lam_max, double tolerance,
                       int max_iter, int max_iter_in);

  // the hard equalities eliminated before the solve (default), or handed to ProxSuite
  void set_elimination(bool enabled);
  void set_active_set_steps(int steps) { qp_.active_set_steps = steps; }
  // the hierarchical formulation (HierarchicalQP) instead of the weighted one
  void set_hierarchical(bool hierarchical);
  // the analytic OSC (AnalyticOSC, constant damping d) instead of a QP; its singularity damping
  // is set_formulation's
  void set_osc(bool osc, double damping);
  long solver_calls() const { return qp_.solver_calls; }
  void set_external_solver(QPFormulation::ExternalSolver solver) { qp_.external = solver; }
  void set_record(bool on) {
    qp_.record = on;
    qp_.recorded.clear();
  }
  const std::vector<QPFormulation::PosedQP>& recorded() const { return qp_.recorded; }
  int failed_level() const { return qp_.failed_level; }
  int active_bounds() const { return qp_.active_bounds(); }

  // ---- after the model and the tasks: sizes, buffers, the level structure
  void finalize();

  // One control step at time t from the state written into the `inputs` arrays (q, v).
  // Returns the Status; the results are in the arrays of `outputs` (τ, x and, in `info`, the
  // model / tasks / solve times [µs], the number of damped directions, that of the force
  // tasks' mode switches and that of the torques clipped to the actuator limits, by the
  // analytic OSC; x = 0 there: it has no decision variables), overwritten by the next step. A solved step's state is copied to
  // `last_state`; a step that does not solve leaves the force tasks' state as it was. The name
  // of a task whose term was not finite is in `culprit`.
  int step(double t, double dt);

  // NumPy views of the kernel's own buffers (kept alive by the kernel object `self`):
  // `inputs` (q, v) writable, the state of the next step; `outputs` (τ, x, info) and
  // `last_state` (q, v of the last solved step) read-only: copy what you keep
  static py::array view(Vec& buffer, py::object self, bool writeable);
  py::tuple inputs(py::object self);
  py::tuple outputs(py::object self);
  py::tuple last_state(py::object self);

  const std::string& culprit() const { return culprit_; }

  // ---- inspection, for the tests
  py::tuple model_terms(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& v);

  py::tuple frame_terms(int slot, const Eigen::Ref<const Vec>& q,
                        const Eigen::Ref<const Vec>& v);

  // the terms of task i at (t, q, v), as computed inside `step` (which advances the force
  // tasks' state, as a solved step does)
  py::list task_terms(int i, double t, const Eigen::Ref<const Vec>& q,
                      const Eigen::Ref<const Vec>& v, double dt);

  // the base rows at (q, v) (constraints.base_dynamics)
  py::tuple base_term(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& v);

  int nq() const { return robot_.model.nq; }
  int nv() const { return robot_.model.nv; }
  std::vector<int> joint_offsets() const;
  void reset() { qp_.reset(); }

 private:
  Robot robot_;
  std::vector<std::unique_ptr<Task>> tasks_;
  std::vector<Term*> hard_;
  std::vector<ForceTask*> force_tasks_;
  Contacts contacts_;
  BaseDynamics base_;
  std::vector<std::vector<Task*>> levels_;
  QPFormulation qp_;
  AnalyticOSC osc_;
  bool use_osc_ = false;
  std::vector<std::vector<Task*>> osc_levels_;  // level 0's tasks, then levels_
  int n_ = 0;
  Vec q_in_, v_in_, q_last_, v_last_;  // the step's state; the last solved step's
  Vec x_, tau_, generalized_, info_;
  std::string culprit_;

  // a new task of type T, appended in the controller's order
  template <typename T>
  T& add(const std::string& name, int level, double weight) {
    auto task = std::make_unique<T>();
    task->name = name;
    task->level = level;
    task->weight = weight;
    T& out = *task;
    tasks_.push_back(std::move(task));
    return out;
  }

  // task i, which must be a T
  template <typename T>
  T& task_as(int i) {
    auto* t = dynamic_cast<T*>(tasks_.at(i).get());
    if (!t)
      throw std::invalid_argument("task " + std::to_string(i) + " (" + tasks_.at(i)->name +
                                  ") is not of the expected type");
    return *t;
  }
};

}  // namespace wbc

