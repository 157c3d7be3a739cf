#pragma once

// A task of the compiled step and what every task reads: the layout of x, the step's context,
// the point contacts (wbc.tasks.point_contact) and the base rows (wbc.constraints).
#include "model.hpp"

#include <array>

namespace wbc {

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

  void update(Robot& robot, const Eigen::Ref<const Vec>& v);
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
  void set_state(Contacts& contacts, bool is_active, double lower, double upper);

  // friction_rows_bounds: fz_min ≤ f_z ≤ fz_max, the four faces ≤ 0
  void cone_bounds();

  void setup(const Layout& layout) override;

  void compute(StepContext& ctx) override;
  Term* second_term() override { return active ? &cone : nullptr; }
};

// a term computed in Python: one that depends on the contacts' state only (contact_force_share,
// regularization: written again when a contact's state changes), or a Python-defined task's
// (written before every step), with the τ_F = Jᵀ F of a wrench it commands (Task.
// generalized_force; empty: none) added to the bias as a force task's is
struct ConstantTask : Task {
  Vec generalized;

  void setup(const Layout& layout) override {
    if (term.A.cols() != layout.n)
      throw std::invalid_argument("task " + name + ": its term has " +
                                  std::to_string(term.A.cols()) + " columns, x has " +
                                  std::to_string(layout.n));
  }
  void compute(StepContext&) override {}
  void add_generalized_force(StepContext& ctx) override {
    if (generalized.size()) ctx.robot.bias += generalized;
  }
};

// constraints.base_dynamics: [M_u  −J_{c,u}ᵀ] x = −bias_u on the unactuated rows u
struct BaseDynamics {
  Term term;

  void setup(int nu, int n);

  void compute(Robot& r, const Contacts& contacts);
};

}  // namespace wbc
