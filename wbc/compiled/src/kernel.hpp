#pragma once

// The compiled control step of wbc, in one call.
//
//     (q, v) -> model update -> every task's linear term -> weighted or hierarchical QP -> tau
//                                                        or the analytic OSC (osc.cpp)   -> tau
//
// The QP: the hard equalities eliminated (EqualityElimination), then warm-started active-set
// steps that end at the exact solution (QPFormulation::active_set_solution), where they do not
// and y = 0 is feasible the primal active-set method (QPFormulation::primal_active_set), and
// ProxSuite's C++ solver for what is left.
//
// Python builds a `Kernel` from the controller's objects (wbc/compiled_step.py): the
// Pinocchio model joint by joint, then one C++ task per Python task, with the same
// parameters. Each piece is the C++ twin of one Python function and says which; the Python
// code holds the derivations, the tests (tests/test_compiled.py) check that the two give the
// same terms and torques. The buffers of the common path (model terms, task terms, costs, the
// QP's matrices and solver) are kept across steps; the spectra of damped directions and a few
// small vectors are allocated when they are used.
//
// The sources, one area per file, each header declaring and its unit defining (so that each
// body is compiled once, and the heavy headers only where they are used):
//   common.hpp             the Eigen types, the step's status, a term
//   dynamics.hpp/.cpp      Pinocchio's algorithms behind plain functions, and Robot's methods
//   model.hpp              Robot: the model and its terms (Pinocchio's types incomplete here)
//   task.hpp, contacts.cpp the Task base, the point contacts, the base rows
//   tasks.hpp              the other tasks and the references evaluated in C++:
//     frame_tasks.cpp      frame and force tasks, references
//     tasks.cpp            joint-space, centroidal and wrench tasks
//   qp.hpp, qp.cpp         the weighted and hierarchical QPs, the singularity spectrum
//     elimination.cpp      the hard equalities eliminated before the solve
//   proxqp.hpp/.cpp        ProxSuite behind a small class
//   osc.hpp/.cpp           the analytic OSC
//   kernel.hpp/.cpp        Kernel: what Python calls
//   bindings.cpp           the pybind11 module (the only unit with pybind11's headers)
//   identity.hpp/.cpp      what the kernel was built from (the only unit given the digest)
//
// Status of a step (`Kernel.step`): 0 solved; 5 a hierarchy kept above a level it did not
// solve (τ from the levels above); anything else (a non-finite state or term, a QP that did
// not solve after ProxSuite's retry and the fallback solver, a non-finite solution) leaves no
// torque: Python sends its safe torque (wbc.controller), with the diagnosis of the hard rows.

#include "osc.hpp"
#include "qp.hpp"
#include "task.hpp"

#include <tuple>

namespace wbc {

struct ForceTask;

// --------------------------------------------------------------------------- the kernel
class Kernel {
 public:
  Kernel() = default;

  // ---- model (wbc.model.RobotModel's Pinocchio model, rebuilt joint by joint)
  int add_joint(const std::string& type, int parent, const Mat4& placement, const Vec3& axis,
                const std::string& name, double mass, const Vec3& lever, const Mat3& inertia);

  void set_dynamics(const Vec& armature, const Vec3& gravity);

  // the inertia a joint carries, replaced (a payload estimated while running: wbc.payload); in
  // effect from the next step's update
  void set_inertia(int joint, double mass, const Vec3& lever, const Mat3& inertia);

  int add_frame(const std::string& name, int parent_joint, const Mat4& placement);

  void set_actuators(const std::vector<int>& v_idx, const Vec& tau_min, const Vec& tau_max);

  // ---- tasks, in the controller's order
  void add_frame_task(const std::string& name, int level, double weight, int slot, bool linear,
                      bool angular, const std::vector<int>& rows, const Vec& kp, const Vec& kd);

  void set_position_setpoint(int task, const Vec3& p);

  void set_position_circle(int task, const Vec3& center, double radius, int e1, int e2,
                           double frequency_hz, double phase);

  void set_orientation_fixed(int task, const Mat3& R);

  // a frame task's representation (representation.hpp; kinds by their enum's value): the
  // position's coordinate frame (origin, world ← coordinate axes) and damping length ε [m],
  // the orientation's and its ε of sin θ
  void set_frame_coordinates(int task, int kind, const Vec3& origin, const Mat3& axes,
                             double eps);
  void set_frame_representation(int task, int kind, double eps);

  // an euler_zxz task's reference (ψ, θ, φ) [rad]: a set point, a sample written before each
  // step, or waypoints (3 × n) joined by minimum jerk
  void set_angles_setpoint(int task, const Vec3& x);
  void set_angles_sample(int task, const Vec3& x, const Vec3& dx, const Vec3& ddx);
  void set_angles_waypoints(int task, const std::vector<double>& times, const Mat& points);

  // a reference sampled in Python before the step (any Trajectory / OrientationTrajectory)
  void set_position_sample(int task, const Vec3& p, const Vec3& dp, const Vec3& ddp);

  void set_orientation_sample(int task, const Mat3& R, const Vec3& w, const Vec3& a);

  // waypoints (wbc.references.Waypoints / OrientationWaypoints), evaluated at each step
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
  // a torque limit's scale s (TorqueLimitsTask.scale), from the next step
  void set_torque_scale(int task, double scale);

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
  // a Python-defined task's commanded τ_F [N·m, nv] for the next step (empty: none)
  void set_constant_force(int task, const Vec& tau);
  // a task's gains or weight, set from Python (effective at the next step)
  void set_gains(int task, const Vec& kp, const Vec& kd);
  void set_weight(int task, double weight);

  // the task's own residual metric and characteristic length (base.task_metric, length_scale)
  void set_task_metric(int task, bool euclidean, const std::vector<int>& angular_rows,
                       double length);

  // a swing foot (SwingFootTask): the frame task's rows are zero while a contact is active
  void set_frame_gate(int task, const std::vector<int>& contact_tasks);

  // a frame task's axes (FrameTask.task_frame): "world", "local" (the task's own frame), or
  // "frame" with the slot of the frame whose axes they are
  void set_frame_task_axes(int task, const std::string& axes, int frame_slot);

  // a frame task's integral action: K_i, ν_max (3 per component; all zero: off)
  void set_frame_integral(int task, const Vec& ki, const Vec& limit);

  // (ν, t of its last advance; NaN: none since the reset), as FrameTask.integral_term
  std::tuple<Vec, double> frame_integral_state(int task);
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

  // feedback: observer, gain K_O per joint and the model's joint friction b, τ_c
  // (RobotModel.friction_torque; the state views come with force_views)
  void set_force_observer(int task, const Vec& gain, const Vec& viscous, const Vec& coulomb);

  void set_force_switching(int task, double contact_threshold, double release_threshold,
                           double ramp_time);

  // a force task, whose state (ForceTask.reset's attributes) and inputs (`reference`: the
  // wrench reference's sample; `reading`: the F/T readings (f_s; m_s)) bindings.cpp gives
  // Python as writable NumPy views
  ForceTask& force_task(int task);

  // the mode switches of a force task's last evaluation, as ForceTask.switch_log's entries
  std::vector<std::tuple<double, int, std::string>> force_switches(int task);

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
  void set_fallback_solver(QPFormulation::ExternalSolver solver) { qp_.fallback = solver; }
  // the hard rows of the last step, (task name, A, lower, upper, equality), the base rows
  // named "base_dynamics": what a failed step's diagnosis reads (nothing is recomputed)
  std::vector<std::tuple<std::string, Mat, Vec, Vec, bool>> hard_terms() const;
  void set_record(bool on) {
    qp_.record = on;
    qp_.recorded.clear();
  }
  const std::vector<QPFormulation::PosedQP>& recorded() const { return qp_.recorded; }
  int failed_level() const { return qp_.failed_level; }
  double hard_inconsistent() const { return qp_.hard_inconsistent; }
  int active_bounds() const { return qp_.active_bounds(); }

  // ---- after the model and the tasks: sizes, buffers, the level structure
  void finalize();

  // One control step at time t from the state written into the `inputs` arrays (q, v).
  // Returns the Status; the results are in the arrays of `outputs` (τ, x and, in `info`, the
  // model / tasks / solve times [µs], the number of damped directions, that of the force
  // tasks' mode switches, that of the torques clipped to the actuator limits by the analytic
  // OSC (x = 0 there: it has no decision variables), that of ProxSuite's cold retries, that
  // of the QPs handed to the fallback solver and the levels of the hierarchy solved),
  // overwritten by the next step. A solved (or partial) step's state is copied to
  // `last_state`; a step that does not solve leaves the force tasks' state as it was. The name
  // of a task whose term was not finite is in `culprit`.
  int step(double t, double dt);

  // the kernel's own buffers, which bindings.cpp gives Python as NumPy views: the inputs (q,
  // v) of the next step, writable; the outputs (τ, x, info) and the last solved step's state
  // (q, v), read-only
  Vec& q_in() { return q_in_; }
  Vec& v_in() { return v_in_; }
  Vec& tau() { return tau_; }
  Vec& x() { return x_; }
  Vec& info() { return info_; }
  Vec& q_last() { return q_last_; }
  Vec& v_last() { return v_last_; }

  const std::string& culprit() const { return culprit_; }

  // ---- inspection, for the tests
  // (M, h, M⁻¹) at (q, v)
  std::tuple<Mat, Vec, Mat> model_terms(const Eigen::Ref<const Vec>& q,
                                        const Eigen::Ref<const Vec>& v);

  // (p, R, J, J v, J̇ v) of a frame at (q, v)
  std::tuple<Vec3, Mat3, Mat, Vec, Vec> frame_terms(int slot, const Eigen::Ref<const Vec>& q,
                                                    const Eigen::Ref<const Vec>& v);

  // the terms of task i at (t, q, v), as computed inside `step` (which advances the force
  // tasks' state, as a solved step does)
  // (A, lower, upper, equality) of each term
  std::vector<std::tuple<Mat, Vec, Vec, bool>> task_terms(int i, double t,
                                                          const Eigen::Ref<const Vec>& q,
                                                          const Eigen::Ref<const Vec>& v,
                                                          double dt);

  // the base rows at (q, v) (constraints.base_dynamics)
  std::tuple<Mat, Vec> base_term(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& v);

  int nq() const;
  int nv() const;
  std::vector<int> joint_offsets() const;
  void reset() { qp_.reset(); }

 private:
  Robot robot_;
  std::vector<std::unique_ptr<Task>> tasks_;
  std::vector<Term*> hard_;
  std::vector<std::string> hard_names_;  // hard_'s, by position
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
