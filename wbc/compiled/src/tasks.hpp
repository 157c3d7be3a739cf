#pragma once

// The tasks of the compiled step (their bodies: tasks.cpp, frame_tasks.cpp, force_task.cpp) and the
// references evaluated in C++.
#include "representation.hpp"
#include "task.hpp"

namespace wbc {

// --- references evaluated in C++ (the others are sampled by their Python objects)
// wbc.references.min_jerk: s, ṡ, s̈ of the minimum-jerk profile from 0 to 1 over
// [t0, t0 + duration]: s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = (t − t0)/duration clipped to [0, 1]
struct MinJerk {
  double s = 0.0, ds = 0.0, dds = 0.0;
};
MinJerk min_jerk(double t, double t0, double duration);

// wbc.references.Waypoints: timed points (t_k, x_k) joined by minimum-jerk segments, x_0
// before t_0, the last point after the last time; `points` holds x_k as columns
struct Waypoints {
  std::vector<double> times;
  Mat points;

  // Waypoints.segment: the segment k → k+1 holding t, and its s, ṡ, s̈
  int segment(double t, MinJerk& mj) const;

  // Waypoints.sample: x = x_k + s Δ, ẋ = ṡ Δ, ẍ = s̈ Δ with Δ = x_{k+1} − x_k
  void sample(double t, Vec3& x, Vec3& dx, Vec3& ddx) const;
};

// wbc.references.OrientationWaypoints: R(t) = R_k exp(s [θu_k]×), ω = R_k θu_k ṡ,
// α = R_k θu_k s̈ with θu_k = log(R_kᵀ R_{k+1}) (computed in Python, `logs`)
struct OrientationWaypoints {
  Waypoints timing;  // its times (no points)
  std::vector<Mat3> rotations;
  std::vector<Vec3> logs;

  void sample(double t, Mat3& R, Vec3& w, Vec3& a) const;
};

// wbc.tasks.frame.FrameTask.compute, in task axes R_t (world, the frame's own or another
// frame's; each 3-block of J, e, ė, ẍ_d, J̇ v rotated by R_tᵀ):
//   A = (R_tᵀ J)[rows] (v̇ columns), b = (R_tᵀ (ẍ_d + K_d (ẋ_d − ẋ) + K_p e − J̇ v) + ν)[rows],
//   e = (p_d − p; log3(R_d Rᵀ)), ν the integral term (FrameTask.advance_integral, K_i > 0),
//   gains per task axis.
// With `gate_sites` it is wbc.tasks.swing.SwingFootTask: rows of zeros (0 · x = 0) while any
// of those contacts is active.
struct FrameTask : Task {
  int slot = 0;
  bool linear = true, angular = true;  // the components, in this order
  std::vector<int> rows;               // selected rows of the stacked components (mask)
  Vec kp, kd;                          // 3 per component

  void set_gains(const Vec& kp_new, const Vec& kd_new) override;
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
  // the representation (representation.hpp): the position reference above is then in its
  // coordinates; an Euler-angle reference is angle_set, angle_wp (angle_kind as position_kind:
  // 0 set point, 2 a sample, 3 waypoints)
  PositionCoordinates coordinates;
  OrientationRepresentation representation;
  int angle_kind = 0;
  Waypoints angle_wp;
  Vec3 angle_set = Vec3::Zero(), dangle_set = Vec3::Zero(), ddangle_set = Vec3::Zero();
  Vec err, derr, ff, drift, b6;
  Vec sigma;  // the feedback's scale per row (1; below 1 near a representation's singularity)
  Mat J6;
  std::vector<int> gate_sites;  // a swing foot's contacts
  // the integral action: ν_k = clip(ν_{k−1} + K_i e_k Δt, ±ν_max) on the mask, once per t
  bool integrating = false;
  Vec ki, ki_limit, integral;
  double integral_t = std::numeric_limits<double>::quiet_NaN();  // t of the last advance
  std::vector<char> in_mask;
  // the task axes (FrameTask.task_frame): world (R_t = I), the frame's own (R_t = R) or
  // another frame's, whose slot is task_frame_slot
  enum class Axes { world, local, frame } axes = Axes::world;
  int task_frame_slot = -1;

  void setup(const Layout& layout) override;

  // FrameTask.reference_errors and the stacked J, J̇ v of the components (world axes):
  // err = e, derr = ė, ff = ẍ_d, drift = J̇ v, J6 = J
  void reference_errors(StepContext& ctx);

  // err, derr, ff, drift and J6 from world into task axes, block by block: x ← R_tᵀ x
  void rotate_to_task_axes(StepContext& ctx);
  // R_t at this step (the identity in world axes)
  Mat3 task_rotation(StepContext& ctx) const;

  // FrameTask.advance_integral, on the error in task axes
  void advance_integral(double t, double dt);

  void compute(StepContext& ctx) override;
};

// np.sign (0 for 0; NaN, which no caller compares, as 0)


// wbc.tasks.force.ForceTask in its task axes R_t (FrameTask's `axes`), with the wrist F/T
// sensor's feedback, the observer's, or none (open loop). Per step, `add_generalized_force`
// (ForceTask.generalized_force), every wrench and twist in task axes (R_tᵀ per 3-block):
//   F_m = measured_wrench (NaN without a sensor), _switch (contact / release thresholds),
//   F_d = desired_wrench (minimum-jerk ramp from the force at the switch),
//   F_cmd = clip(F_d − D ẋ_t + K_P e + I, ±F_max) on the force axes, e = F_d − F_m,
//   İ = K_I e unless saturated, |I| ≤ I_max, and c F_m added on the motion axes;
//   bias += Jᵀ blkdiag(R_t, R_t) F_cmd.
// Then `compute` (ForceTask.compute): the frame_pose rows on Ω_m = motion_axes ∧ ¬in_force and
// zero-acceleration rows J v̇ = −J̇ v on the axes in force control, in axis order (the row count
// changes with the mode; term.A is re-sized only then).
//
// The state of ForceTask.reset lives in `state`: the Python task's attributes of the same names
// are NumPy views of it (wbc/compiled_step.py). A step the kernel does not solve restores it
// as it was before the step (Kernel::step): the next step starts from there.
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
  // the model's joint friction τ_f = b ∘ v + τ_c ∘ sgn(v) (RobotModel.friction_torque), nv each
  bool friction_known = false;
  Vec viscous_friction, coulomb_friction;
  Vec joint_torques;  // τ measured over the last period (nv, 0 on unactuated rows), from Python
  dynamics::DataPtr observer_data;  // the observer's own Data, as in Python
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

  void setup(const Layout& layout) override;

  bool feedback() const { return sensor_slot >= 0 || observer; }

  // MomentumObserver.update at (q, v) with the torques τ of the period that just ended:
  //   integral += (τ + Cᵀ v − g + r)|previous · dt,   r = K_O (M v − p0 − integral),
  // then ForceTask._observer_wrench: F_m = −(J Jᵀ + λ² I)⁻¹ J r (λ = 1e-3, world axes = task
  // axes here), the robot's wrench on its environment
  void observe(StepContext& ctx, const FrameSlot& f);

  // ForceTask.measured_wrench: the robot's wrench on its environment about the frame's origin,
  //   f = R_s f_s + m_tool g,   m = R_s m_s + (R_s r) × (m_tool g) + (p_s − p) × f
  void measure(const Robot& robot, const Vec3& p);

  // ForceTask._switch: an approaching axis switches to force control when the measured force,
  // signed like the reference, reaches F_c; a force axis back to motion once the ramp is over
  // and |reference| < release_threshold. The integral restarts from 0 either way.
  void switch_modes(double t);

  void add_generalized_force(StepContext& ctx) override;

  void compute(StepContext& ctx) override;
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
void select_velocities(Term& term, const std::vector<int>& v_idx, int n, bool equality);

// wbc.tasks.posture.PostureTask.compute:
//   S v̇ = q̈_d + K_d (q̇_d − q̇) + K_p (q_d − q) on the actuated joints.
struct PostureTask : Task {
  std::vector<int> q_idx, v_idx;
  Vec kp, kd, target, velocity, acceleration;  // the reference's sample

  void set_gains(const Vec& kp_new, const Vec& kd_new) override;

  void setup(const Layout& layout) override { select_velocities(term, v_idx, layout.n, true); }
  bool joint_space() const override { return true; }

  void compute(StepContext& ctx) override;
};

// wbc.tasks.limit_margin.LimitMarginTask.compute: per actuated joint i the rows
// a_vel (v̇ − t_vel) and a_pos (v̇ − t_pos) (velocity rows first), with the smooth activation
// σ(u) = u² (3 − 2u) of u clipped to [0, 1]; v_max, margin = inf and low, high = ∓inf where a
// joint has no limit (no row then: a = 0)
struct LimitMarginTask : Task {
  std::vector<int> q_idx, v_idx;
  Vec v_max, low, high, margin;
  double start = 0.6, velocity_gain = 20.0, position_kp = 100.0, position_kd = 20.0;

  static double activation(double u);

  void setup(const Layout& layout) override;

  void compute(StepContext& ctx) override;
};

// wbc.tasks.joint_limits.ViableBounds (Del Prete 2018), entry by entry in the same order.
struct JointLimitsTask : Task {
  std::vector<int> q_idx, v_idx;
  Vec q_min, q_max, dq_max, ddq_max;

  void setup(const Layout& layout) override { select_velocities(term, v_idx, layout.n, false); }

  // the largest q̈ after which the joint can still brake with a before `limit`
  static double viable(double q, double dq, double limit, double a_dt2, double dt,
                       double dt2, double neg_a);

  void compute(StepContext& ctx) override;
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

  void set_gains(const Vec& kp_new, const Vec& kd_new) override;
  // reference: 0 set point (offset), 1 Sinusoid (offset + amplitude sin(ω t + phase)), 2 a
  // sample (offset, d_offset, dd_offset) written before each step, 3 waypoints (waypoints)
  int kind = 0;
  Waypoints waypoints;
  Vec3 offset = Vec3::Zero(), amplitude = Vec3::Zero(), omega = Vec3::Zero(),
       phase = Vec3::Zero(), d_offset = Vec3::Zero(), dd_offset = Vec3::Zero();

  void setup(const Layout& layout) override;

  void compute(StepContext& ctx) override;
};

// wbc.tasks.contact_wrench.ContactWrenchTask: Σ_i (f_i; (p_i − p_o) × f_i) = 0
struct ContactWrenchTask : Task {
  int slot = 0;               // the frame o
  std::vector<int> sites;     // contact sites (indices into Contacts)

  void setup(const Layout& layout) override;

  void compute(StepContext& ctx) override;
};



// wbc.tasks.momentum.AngularMomentumTask.compute (its own Data, as the Python task's):
//   (A_G v̇)_ang = (k̇_d + K_p (k_d − k_G) − (Ȧ_G v)_ang)[mask], k_G = (A_G v)_ang
struct AngularMomentumTask : Task {
  std::vector<int> rows;
  Vec3 kp, value = Vec3::Zero(), rate = Vec3::Zero();  // reference k_d and k̇_d

  void set_gains(const Vec& kp_new, const Vec& kd_new) override;
  dynamics::DataPtr data;  // its own
  Mat Ag, dAg;

  void setup(const Layout& layout) override;

  void compute(StepContext& ctx) override;
};

}  // namespace wbc
