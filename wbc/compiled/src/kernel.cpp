// The compiled step: the methods of Kernel (kernel.hpp); the Python bindings are bindings.cpp.
#include "kernel.hpp"
#include "tasks.hpp"

#include <pinocchio/multibody.hpp>
#include <pinocchio/spatial.hpp>

namespace wbc {

namespace {

pinocchio::SE3 se3(const Mat4& T) {
  return pinocchio::SE3(Mat3(T.topLeftCorner<3, 3>()), Vec3(T.topRightCorner<3, 1>()));
}

}  // namespace


int Kernel::add_joint(const std::string& type, int parent, const Mat4& placement, const Vec3& axis,
                const std::string& name, double mass, const Vec3& lever, const Mat3& inertia) {
  using namespace pinocchio;
  JointModel joint;
  if (type == "JointModelRX") joint = JointModelRX();
  else if (type == "JointModelRY") joint = JointModelRY();
  else if (type == "JointModelRZ") joint = JointModelRZ();
  else if (type == "JointModelRevoluteUnaligned") joint = JointModelRevoluteUnaligned(axis);
  else if (type == "JointModelPX") joint = JointModelPX();
  else if (type == "JointModelPY") joint = JointModelPY();
  else if (type == "JointModelPZ") joint = JointModelPZ();
  else if (type == "JointModelPrismaticUnaligned") joint = JointModelPrismaticUnaligned(axis);
  else if (type == "JointModelFreeFlyer") joint = JointModelFreeFlyer();
  else throw std::invalid_argument("joint " + name + ": type " + type + " is not compiled");
  const JointIndex id = robot_.model.addJoint(JointIndex(parent), joint, se3(placement), name);
  robot_.model.appendBodyToJoint(id, Inertia(mass, lever, Symmetric3(inertia)),
                                 SE3::Identity());
  return int(id);
}

void Kernel::set_inertia(int joint, double mass, const Vec3& lever, const Mat3& inertia) {
  if (joint < 1 || joint >= int(robot_.model.njoints))
    throw std::invalid_argument("set_inertia: no joint " + std::to_string(joint));
  robot_.model.inertias[std::size_t(joint)] =
      pinocchio::Inertia(mass, lever, pinocchio::Symmetric3(inertia));
}

void Kernel::set_dynamics(const Vec& armature, const Vec3& gravity) {
  robot_.model.armature = armature;
  robot_.model.gravity.linear(gravity);
}

int Kernel::add_frame(const std::string& name, int parent_joint, const Mat4& placement) {
  const auto id = robot_.model.addFrame(pinocchio::Frame(
      name, pinocchio::JointIndex(parent_joint), se3(placement), pinocchio::OP_FRAME));
  FrameSlot slot;
  slot.id = id;
  robot_.frames.push_back(slot);
  return int(robot_.frames.size()) - 1;
}

void Kernel::set_actuators(const std::vector<int>& v_idx, const Vec& tau_min, const Vec& tau_max) {
  robot_.actuated = v_idx;
  robot_.tau_min = tau_min;
  robot_.tau_max = tau_max;
}

void Kernel::add_frame_task(const std::string& name, int level, double weight, int slot, bool linear,
                      bool angular, const std::vector<int>& rows, const Vec& kp, const Vec& kd) {
  auto* t = &add<FrameTask>(name, level, weight);
  t->slot = slot;
  t->linear = linear;
  t->angular = angular;
  t->rows = rows;
  t->kp = kp;
  t->kd = kd;
}

void Kernel::set_position_setpoint(int task, const Vec3& p) {
  auto& t = task_as<FrameTask>(task);
  t.position_kind = 0;
  t.p_set = p;
  t.dp_set.setZero();  // a set point: no velocity or acceleration (SetPoint.sample)
  t.ddp_set.setZero();
}

void Kernel::set_position_circle(int task, const Vec3& center, double radius, int e1, int e2,
                           double frequency_hz, double phase) {
  auto& t = task_as<FrameTask>(task);
  t.position_kind = 1;
  t.center = center;
  t.radius = radius;
  t.e1 = e1;
  t.e2 = e2;
  t.omega = 2.0 * M_PI * frequency_hz;
  t.phase = phase;
}

void Kernel::set_orientation_fixed(int task, const Mat3& R) {
  auto& t = task_as<FrameTask>(task);
  t.orientation_waypoints = false;
  t.R_ref = R;
  t.w_ref.setZero();
  t.a_ref.setZero();
}

void Kernel::set_position_sample(int task, const Vec3& p, const Vec3& dp, const Vec3& ddp) {
  auto& t = task_as<FrameTask>(task);
  t.position_kind = 2;
  t.p_set = p;
  t.dp_set = dp;
  t.ddp_set = ddp;
}

void Kernel::set_orientation_sample(int task, const Mat3& R, const Vec3& w, const Vec3& a) {
  auto& t = task_as<FrameTask>(task);
  t.orientation_waypoints = false;
  t.R_ref = R;
  t.w_ref = w;
  t.a_ref = a;
}

namespace {

// checked waypoints (wbc.references.Waypoints)
Waypoints waypoints(const std::vector<double>& times, const Mat& points) {
  if (times.empty() || points.rows() != 3 || points.cols() != Eigen::Index(times.size()))
    throw std::invalid_argument("waypoints: expected 3 × " + std::to_string(times.size()) +
                                " points");
  return {times, points};
}

}  // namespace

void Kernel::set_position_waypoints(int task, const std::vector<double>& times, const Mat& points) {
  auto& t = task_as<FrameTask>(task);
  t.position_wp = waypoints(times, points);
  t.position_kind = 3;
}

void Kernel::set_orientation_waypoints(int task, const std::vector<double>& times,
                                 const std::vector<Mat3>& rotations,
                                 const std::vector<Vec3>& logs) {
  if (times.empty() || rotations.size() != times.size() ||
      logs.size() + 1 != rotations.size())
    throw std::invalid_argument("orientation waypoints: expected as many rotations as times "
                                "and one log fewer");
  auto& t = task_as<FrameTask>(task);
  t.orientation_wp.timing.times = times;
  t.orientation_wp.rotations = rotations;
  t.orientation_wp.logs = logs;
  t.orientation_waypoints = true;
}

void Kernel::set_com_waypoints(int task, const std::vector<double>& times, const Mat& points) {
  auto& t = task_as<CoMTask>(task);
  t.waypoints = waypoints(times, points);
  t.kind = 3;
}

void Kernel::set_com_sample(int task, const Vec3& c, const Vec3& dc, const Vec3& ddc) {
  auto* t = &task_as<CoMTask>(task);
  t->kind = 2;
  t->offset = c;
  t->d_offset = dc;
  t->dd_offset = ddc;
}

void Kernel::add_angular_momentum(const std::string& name, int level, double weight,
                            const std::vector<int>& rows, const Vec3& kp) {
  auto* t = &add<AngularMomentumTask>(name, level, weight);
  t->rows = rows;
  t->kp = kp;
}

void Kernel::set_momentum_sample(int task, const Vec3& value, const Vec3& rate) {
  auto* t = &task_as<AngularMomentumTask>(task);
  t->value = value;
  t->rate = rate;
}

void Kernel::add_constant(const std::string& name, int level, double weight, const Mat& A,
                    const Vec& lower, const Vec& upper, bool equality) {
  auto* t = &add<ConstantTask>(name, level, weight);
  t->term.A = A;
  t->term.lower = lower;
  t->term.upper = upper;
  t->term.equality = equality;
}

void Kernel::add_posture(const std::string& name, int level, double weight,
                   const std::vector<int>& q_idx, const std::vector<int>& v_idx, const Vec& kp,
                   const Vec& kd, const Vec& target) {
  auto* t = &add<PostureTask>(name, level, weight);
  t->q_idx = q_idx;
  t->v_idx = v_idx;
  t->kp = kp;
  t->kd = kd;
  t->target = target;
  t->velocity = t->acceleration = Vec::Zero(target.size());
}

void Kernel::add_limit_margin(const std::string& name, int level, double weight,
                              const std::vector<int>& q_idx, const std::vector<int>& v_idx,
                              const Vec& v_max, const Vec& low, const Vec& high,
                              const Vec& margin, double start, double velocity_gain,
                              double position_kp, double position_kd) {
  const auto na = Eigen::Index(v_idx.size());
  if (Eigen::Index(q_idx.size()) != na || v_max.size() != na || low.size() != na ||
      high.size() != na || margin.size() != na)
    throw std::invalid_argument("limit margin " + name + ": one entry per actuated joint");
  auto* t = &add<LimitMarginTask>(name, level, weight);
  t->q_idx = q_idx;
  t->v_idx = v_idx;
  t->v_max = v_max;
  t->low = low;
  t->high = high;
  t->margin = margin;
  t->start = start;
  t->velocity_gain = velocity_gain;
  t->position_kp = position_kp;
  t->position_kd = position_kd;
}

void Kernel::set_posture_sample(int task, const Vec& target, const Vec& velocity,
                          const Vec& acceleration) {
  auto* t = &task_as<PostureTask>(task);
  const auto na = t->target.size();
  if (target.size() != na || velocity.size() != na || acceleration.size() != na)
    throw std::invalid_argument("posture reference: expected " + std::to_string(na) +
                                " values");
  t->target = target;
  t->velocity = velocity;
  t->acceleration = acceleration;
}

void Kernel::add_joint_limits(const std::string& name, int level, const std::vector<int>& q_idx,
                        const std::vector<int>& v_idx, const Vec& q_min, const Vec& q_max,
                        const Vec& dq_max, const Vec& ddq_max) {
  auto* t = &add<JointLimitsTask>(name, level, 1.0);
  t->q_idx = q_idx;
  t->v_idx = v_idx;
  t->q_min = q_min;
  t->q_max = q_max;
  t->dq_max = dq_max;
  t->ddq_max = ddq_max;
}

void Kernel::add_torque_limits(const std::string& name, int level, double scale) {
  auto* t = &add<TorqueLimitsTask>(name, level, 1.0);
  t->scale = scale;
}

void Kernel::set_torque_scale(int task, double scale) {
  auto& t = task_as<TorqueLimitsTask>(task);
  if (!(scale > 0.0 && scale <= 1.0))
    throw std::invalid_argument("task " + t.name + ": scale in (0, 1], got " +
                                std::to_string(scale));
  t.scale = scale;
}

void Kernel::add_point_contact(const std::string& name, int slot, int parent_joint, double kc,
                         double mu, double fz_min, double fz_max) {
  ContactSite site;
  site.name = name;
  site.slot = slot;
  site.parent = parent_joint;
  site.kc = kc;
  contacts_.sites.push_back(site);
  auto* t = &add<PointContactTask>(name, 0, 1.0);
  t->site = int(contacts_.sites.size()) - 1;
  t->mu = mu;
  t->fz_min = fz_min;
  t->fz_max = fz_max;
}

void Kernel::add_com(const std::string& name, int level, double weight, const std::vector<int>& rows,
               const Vec3& kp, const Vec3& kd) {
  auto* t = &add<CoMTask>(name, level, weight);
  t->rows = rows;
  t->kp = kp;
  t->kd = kd;
  robot_.need_com = true;
}

void Kernel::set_com_reference(int task, int kind, const Vec3& offset, const Vec3& amplitude,
                         const Vec3& frequency_hz, const Vec3& phase) {
  auto* t = &task_as<CoMTask>(task);
  t->kind = kind;
  t->offset = offset;
  t->amplitude = amplitude;
  t->omega = 2.0 * M_PI * frequency_hz;
  t->phase = phase;
  t->d_offset.setZero();  // only a sample (kind 2) has its own rates
  t->dd_offset.setZero();
}

void Kernel::add_contact_wrench(const std::string& name, int level, double weight, int slot) {
  auto* t = &add<ContactWrenchTask>(name, level, weight);
  t->slot = slot;
}

void Kernel::set_contact_wrench_contacts(int task, const std::vector<int>& contact_tasks) {
  auto& t = task_as<ContactWrenchTask>(task);
  t.sites.clear();
  for (int i : contact_tasks) t.sites.push_back(task_as<PointContactTask>(i).site);
}

void Kernel::set_contact_state(int task, bool active, double fz_min, double fz_max) {
  task_as<PointContactTask>(task).set_state(contacts_, active, fz_min, fz_max);
}

void Kernel::set_constant_force(int task, const Vec& tau) {
  auto& t = task_as<ConstantTask>(task);
  if (tau.size() != 0 && tau.size() != robot_.model.nv)
    throw std::invalid_argument("task " + t.name + ": its generalized force has " +
                                std::to_string(tau.size()) + " entries, the model " +
                                std::to_string(robot_.model.nv));
  t.generalized = tau;
}

void Kernel::set_constant(int task, const Mat& A, const Vec& lower, const Vec& upper,
                          bool equality) {
  Term& term = task_as<ConstantTask>(task).term;
  if (A.cols() != term.A.cols() || lower.size() != A.rows() || upper.size() != A.rows())
    throw std::invalid_argument("task " + tasks_.at(task)->name + ": a term of " +
                                std::to_string(A.rows()) + " x " + std::to_string(A.cols()) +
                                " with " + std::to_string(lower.size()) + " and " +
                                std::to_string(upper.size()) + " bounds; x has " +
                                std::to_string(term.A.cols()) + " entries");
  term.A = A;
  term.lower = lower;
  term.upper = upper;
  term.equality = equality;
}

void Kernel::set_gains(int task, const Vec& kp, const Vec& kd) {
  tasks_.at(task)->set_gains(kp, kd);
}

void Kernel::set_weight(int task, double weight) {
  if (!(weight >= 0.0) || !std::isfinite(weight))
    throw std::invalid_argument("task " + tasks_.at(task)->name + ": weight must be finite and "
                                ">= 0, got " + std::to_string(weight));
  tasks_.at(task)->weight = weight;
}

void Kernel::set_task_metric(int task, bool euclidean, const std::vector<int>& angular_rows,
                             double length) {
  Task& t = *tasks_.at(task);
  if (!(length >= 0.0) || !std::isfinite(length))
    throw std::invalid_argument("task " + t.name + ": characteristic_length must be finite and "
                                ">= 0, got " + std::to_string(length));
  t.euclidean = euclidean;
  t.angular_rows = angular_rows;
  t.length = length;
}

void Kernel::set_frame_gate(int task, const std::vector<int>& contact_tasks) {
  auto& t = task_as<FrameTask>(task);
  t.gate_sites.clear();
  for (int i : contact_tasks) t.gate_sites.push_back(task_as<PointContactTask>(i).site);
}

void Kernel::set_frame_coordinates(int task, int kind, const Vec3& origin, const Mat3& axes,
                                   double eps) {
  auto& t = task_as<FrameTask>(task);
  if (kind < 0 || kind > 2 || !t.linear || !(eps > 0.0) ||
      !(axes.transpose() * axes).isApprox(Mat3::Identity(), 1e-9))
    throw std::invalid_argument("task " + t.name + ": coordinates need kind 0, 1 or 2, a "
                                "position, eps > 0 and orthonormal axes");
  t.coordinates = {Coordinates(kind), origin, axes, eps};
}

void Kernel::set_frame_representation(int task, int kind, double eps) {
  auto& t = task_as<FrameTask>(task);
  if (kind < 0 || kind > 3 || !t.angular || !(eps > 0.0))
    throw std::invalid_argument("task " + t.name + ": a representation needs kind 0 to 3, "
                                "an orientation and eps > 0");
  t.representation = {Representation(kind), eps};
}

void Kernel::set_angles_setpoint(int task, const Vec3& x) {
  set_angles_sample(task, x, Vec3::Zero(), Vec3::Zero());
}

void Kernel::set_angles_sample(int task, const Vec3& x, const Vec3& dx, const Vec3& ddx) {
  auto& t = task_as<FrameTask>(task);
  t.angle_kind = dx.isZero(0.0) && ddx.isZero(0.0) ? 0 : 2;
  t.angle_set = x;
  t.dangle_set = dx;
  t.ddangle_set = ddx;
}

void Kernel::set_angles_waypoints(int task, const std::vector<double>& times, const Mat& points) {
  auto& t = task_as<FrameTask>(task);
  t.angle_wp = waypoints(times, points);
  t.angle_kind = 3;
}

void Kernel::set_frame_task_axes(int task, const std::string& axes, int frame_slot) {
  auto& t = task_as<FrameTask>(task);
  if (axes == "world") t.axes = FrameTask::Axes::world;
  else if (axes == "local") t.axes = FrameTask::Axes::local;
  else if (axes == "frame" && frame_slot >= 0 && frame_slot < int(robot_.frames.size()))
    t.axes = FrameTask::Axes::frame;
  else
    throw std::invalid_argument("task " + t.name + ": task axes 'world', 'local' or 'frame' "
                                "with a frame slot, got '" + axes + "' and slot " +
                                std::to_string(frame_slot));
  t.task_frame_slot = t.axes == FrameTask::Axes::frame ? frame_slot : -1;
}

void Kernel::set_frame_integral(int task, const Vec& ki, const Vec& limit) {
  auto& t = task_as<FrameTask>(task);
  t.ki = ki;
  t.ki_limit = limit;
  t.integrating = (ki.array() != 0.0).any();
}

std::tuple<Vec, double> Kernel::frame_integral_state(int task) {
  auto& t = task_as<FrameTask>(task);
  return {Vec(t.integral), t.integral_t};
}

void Kernel::set_frame_integral_state(int task, const Vec& integral, double t_last) {
  auto& t = task_as<FrameTask>(task);
  if (integral.size() != t.integral.size())
    throw std::invalid_argument("task " + t.name + ": expected " +
                                std::to_string(t.integral.size()) + " integral components");
  t.integral = integral;
  t.integral_t = t_last;
}

void Kernel::add_force_task(const std::string& name, int level, double weight, int slot,
                      const Vec& kp, const Vec& kd, const std::vector<bool>& force_axes,
                      const std::vector<bool>& motion_axes) {
  auto* t = &add<ForceTask>(name, level, weight);
  t->slot = slot;
  t->kp = kp;
  t->kd = kd;
  for (int i = 0; i < 6; ++i) {
    t->force_axes[i] = force_axes.at(i);
    t->motion_axes[i] = motion_axes.at(i);
  }
  force_tasks_.push_back(t);
}

void Kernel::set_force_law(int task, const Vec& force_kp, const Vec& force_ki, const Vec& damping,
                     const Vec& integral_limit, const Vec& force_limit,
                     double motion_compensation) {
  auto& t = task_as<ForceTask>(task);
  t.force_kp = force_kp;
  t.force_ki = force_ki;
  t.damping = damping;
  t.integral_limit = integral_limit;
  t.force_limit = force_limit;
  t.motion_compensation = motion_compensation;
}

void Kernel::set_force_sensor(int task, int site_slot, bool torque_sensor, double tool_mass,
                        const Vec3& tool_com) {
  auto& t = task_as<ForceTask>(task);
  t.sensor_slot = site_slot;
  t.torque_sensor = torque_sensor;
  t.tool_mass = tool_mass;
  t.tool_com = tool_com;
}

void Kernel::set_force_observer(int task, const Vec& gain, const Vec& viscous,
                                const Vec& coulomb) {
  auto& t = task_as<ForceTask>(task);
  const int nv = robot_.model.nv;
  if (gain.size() != nv || viscous.size() != nv || coulomb.size() != nv)
    throw std::invalid_argument("observer gain and friction: expected " + std::to_string(nv) +
                                " values each");
  t.observer = true;
  t.observer_gain = gain;
  t.viscous_friction = viscous;
  t.coulomb_friction = coulomb;
  t.friction_known = (viscous.array() != 0.0).any() || (coulomb.array() != 0.0).any();
  t.joint_torques = Vec::Zero(nv);
  for (Vec* x : {&t.state.obs_integral, &t.state.obs_r, &t.state.obs_p0,
                 &t.state.obs_state_term})
    *x = Vec::Zero(nv);
  t.state.obs_started = Vec::Zero(1);
}

void Kernel::set_force_switching(int task, double contact_threshold, double release_threshold,
                           double ramp_time) {
  auto& t = task_as<ForceTask>(task);
  t.switching = true;
  t.contact_threshold = contact_threshold;
  t.release_threshold = release_threshold;
  t.ramp_time = ramp_time;
}

ForceTask& Kernel::force_task(int task) { return task_as<ForceTask>(task); }

std::vector<std::tuple<double, int, std::string>> Kernel::force_switches(int task) {
  const auto& t = task_as<ForceTask>(task);
  std::vector<std::tuple<double, int, std::string>> out;
  for (int k = 0; k < t.n_switches; ++k) {
    const auto& s = t.switches[k];
    out.emplace_back(s.t, s.axis, s.to_force ? "force" : "motion");
  }
  return out;
}

void Kernel::set_formulation(bool dynamic, double threshold, double lam_max, double tolerance,
                       int max_iter, int max_iter_in) {
  qp_.dynamic = dynamic;
  qp_.damping.threshold = threshold;
  qp_.damping.lam_max = lam_max;
  qp_.tolerance = tolerance;
  qp_.max_iter = max_iter;
  qp_.max_iter_in = max_iter_in;
}

void Kernel::set_elimination(bool enabled) {
  qp_.elimination.enabled = enabled;
  qp_.reset();
}

void Kernel::set_hierarchical(bool hierarchical) {
  qp_.hierarchical = hierarchical;
  qp_.reset();
}

void Kernel::set_osc(bool osc, double damping) {
  use_osc_ = osc;
  osc_.damping = damping;
}

void Kernel::finalize() {
  if (use_osc_ && (!contacts_.sites.empty() || !robot_.unactuated.empty()))
    throw std::invalid_argument("the analytic OSC is compiled for a fixed base without "
                                "contacts");
  robot_.finalize();
  const int nv = robot_.model.nv;
  const int n = nv + 3 * int(contacts_.sites.size());  // x = [v̇; f_1; …; f_k]
  n_ = n;
  for (FrameSlot& f : robot_.frames) f.J = Mat::Zero(6, nv);
  contacts_.groups.clear();
  contacts_.group_of.assign(contacts_.sites.size(), -1);
  contacts_.n = n;
  for (std::size_t i = 0; i < contacts_.sites.size(); ++i) {
    ContactSite& c = contacts_.sites[i];
    c.force_col = nv + 3 * int(i);
    auto g = std::find_if(contacts_.groups.begin(), contacts_.groups.end(),
                          [&](const ContactGroup& grp) {
                            return contacts_.sites[grp.members.front()].parent == c.parent;
                          });
    if (g == contacts_.groups.end()) {
      contacts_.groups.emplace_back();
      contacts_.groups.back().members.push_back(int(i));
      contacts_.group_of[i] = int(contacts_.groups.size()) - 1;
    } else {
      g->members.push_back(int(i));
      contacts_.group_of[i] = int(g - contacts_.groups.begin());
    }
  }
  hard_.clear();
  hard_names_.clear();
  levels_.clear();
  const auto add_hard = [&](Term* term, const std::string& name) {
    hard_.push_back(term);
    hard_names_.push_back(name);
  };
  if (!robot_.unactuated.empty()) {
    base_.setup(int(robot_.unactuated.size()), n);
    add_hard(&base_.term, "base_dynamics");
  }
  std::vector<int> level_ids;
  const Layout layout{nv, n, robot_.na(), robot_.model, contacts_};
  for (auto& t : tasks_) {
    t->setup(layout);
    if (t->level == 0) {
      auto* contact = dynamic_cast<PointContactTask*>(t.get());
      if (contact == nullptr) {
        add_hard(&t->term, t->name);
      } else {  // a group of several: its reduced rows, where its first member's would be
        ContactGroup& g = contacts_.groups[contacts_.group_of[contact->site]];
        if (g.members.size() == 1) add_hard(&t->term, t->name);
        else if (g.members.front() == contact->site) {  // named by all its members
          std::string names;
          for (int m : g.members) names += (names.empty() ? "" : "+") + contacts_.sites[m].name;
          add_hard(&g.term, names);
        }
      }
      if (Term* second = t->second_term()) add_hard(second, t->name);
    } else if (std::find(level_ids.begin(), level_ids.end(), t->level) == level_ids.end()) {
      level_ids.push_back(t->level);
    }
  }
  std::sort(level_ids.begin(), level_ids.end());
  for (int id : level_ids) {
    std::vector<Task*> level;
    for (auto& t : tasks_)
      if (t->level == id) level.push_back(t.get());
    levels_.push_back(level);
  }
  osc_levels_.assign(1, {});
  for (auto& t : tasks_)
    if (t->level == 0) osc_levels_[0].push_back(t.get());
  osc_levels_.insert(osc_levels_.end(), levels_.begin(), levels_.end());
  x_ = Vec::Zero(n);
  q_in_ = q_last_ = dynamics::neutral(robot_.model);
  v_in_ = v_last_ = Vec::Zero(nv);
  tau_ = Vec::Zero(robot_.na());
  generalized_ = Vec::Zero(nv);
  info_ = Vec::Zero(9);
}

int Kernel::step(double t, double dt) {
  const auto t0 = Clock::now();
  ForceStateGuard force_state(force_tasks_);
  const int nv = robot_.model.nv;
  const Eigen::Ref<const Vec> q(q_in_), v(v_in_);
  int damped = 0, clipped = 0;
  culprit_.clear();
  int status = kSolved;
  info_.setZero();
  const long retries = qp_.solver_retries, fallbacks = qp_.solver_fallbacks;
  qp_.levels_solved = int(levels_.size());
  if (!(q.allFinite() && v.allFinite())) return kNonFiniteState;
  robot_.update(q, v);
  const auto t1 = Clock::now();
  contacts_.update(robot_, v);
  StepContext ctx{robot_, q, v, t, dt, contacts_};
  for (auto& task : tasks_) task->add_generalized_force(ctx);
  for (auto& task : tasks_) {
    task->compute(ctx);
    const Term* second = task->second_term();
    if (!task->term.finite() || (second && !second->finite())) {
      culprit_ = task->name;
      return kNonFiniteTerm;
    }
  }
  for (const ContactGroup& g : contacts_.groups)
    if (g.members.size() > 1 && !g.term.finite()) {
      culprit_ = contacts_.sites[g.members.front()].name;
      return kNonFiniteTerm;
    }
  if (!robot_.unactuated.empty()) base_.compute(robot_, contacts_);
  const auto t2 = Clock::now();
  if (use_osc_) {
    try {
      status = osc_.solve(robot_, q, osc_levels_, qp_.damping, generalized_, damped);
    } catch (const std::exception&) {
      status = kQPFailed;
    }
    if (status == kSolved)  // AnalyticOSC.solve: clipped to the actuator limits, counted
      for (int i = 0; i < robot_.na(); ++i) {
        const double raw = generalized_[robot_.actuated[i]];
        tau_[i] = std::clamp(raw, robot_.tau_min[i], robot_.tau_max[i]);
        clipped += tau_[i] != raw;
      }
  } else {
    try {
      status = qp_.solve(robot_, q, hard_, levels_, n_, x_, damped);
    } catch (const std::exception&) {
      status = kQPFailed;
      qp_.reset();
    }
  }
  const bool solution = status == kSolved || status == kPartial;
  if (solution && !use_osc_) {
    // base.torques_from_solution: τ = S (M v̇ + bias − Σ J_cᵀ f)
    generalized_.noalias() = robot_.M * x_.head(nv);
    generalized_ += robot_.bias;
    for (const ContactSite& c : contacts_.sites)
      generalized_.noalias() -=
          robot_.frames[c.slot].J.topRows<3>().transpose() * x_.segment<3>(c.force_col);
    for (int i = 0; i < robot_.na(); ++i) tau_[i] = generalized_[robot_.actuated[i]];
    if (!tau_.allFinite()) status = kNonFiniteSolution;
  }
  if (status == kSolved || status == kPartial) {
    q_last_ = q_in_;
    v_last_ = v_in_;
    force_state.keep = true;
  }
  int switches = 0;
  for (const ForceTask* f : force_tasks_) switches += f->n_switches;
  const auto t3 = Clock::now();
  info_ << micros(t0, t1), micros(t1, t2), micros(t2, t3), double(damped), double(switches),
      double(clipped), double(qp_.solver_retries - retries),
      double(qp_.solver_fallbacks - fallbacks), double(qp_.levels_solved);
  return status;
}

std::tuple<Mat, Vec, Mat> Kernel::model_terms(const Eigen::Ref<const Vec>& q,
                                              const Eigen::Ref<const Vec>& v) {
  robot_.update(q, v);
  return {robot_.M, robot_.h, Mat(robot_.M_inv(q))};
}

std::tuple<Vec3, Mat3, Mat, Vec, Vec> Kernel::frame_terms(int slot, const Eigen::Ref<const Vec>& q,
                                                          const Eigen::Ref<const Vec>& v) {
  robot_.update(q, v);
  FrameSlot& f = robot_.frame(slot);
  const auto& oMf = robot_.data->oMf[f.id];
  return {Vec3(oMf.translation()), Mat3(oMf.rotation()), f.J, Vec(f.velocity), Vec(f.drift)};
}

std::vector<std::tuple<Mat, Vec, Vec, bool>> Kernel::task_terms(int i, double t,
                                                                const Eigen::Ref<const Vec>& q,
                                                                const Eigen::Ref<const Vec>& v,
                                                                double dt) {
  robot_.update(q, v);
  contacts_.update(robot_, v);
  StepContext ctx{robot_, q, v, t, dt, contacts_};
  for (auto& other : tasks_) other->add_generalized_force(ctx);  // as `step` (bias)
  Task& task = *tasks_.at(i);
  task.compute(ctx);
  std::vector<std::tuple<Mat, Vec, Vec, bool>> terms;
  terms.emplace_back(task.term.A, task.term.lower, task.term.upper, task.term.equality);
  if (const Term* c = task.second_term())
    terms.emplace_back(c->A, c->lower, c->upper, c->equality);
  return terms;
}

std::vector<std::tuple<std::string, Mat, Vec, Vec, bool>> Kernel::hard_terms() const {
  std::vector<std::tuple<std::string, Mat, Vec, Vec, bool>> out;
  for (std::size_t i = 0; i < hard_.size(); ++i)
    out.emplace_back(hard_names_[i], hard_[i]->A, hard_[i]->lower, hard_[i]->upper,
                     hard_[i]->equality);
  return out;
}

std::tuple<Mat, Vec> Kernel::base_term(const Eigen::Ref<const Vec>& q,
                                       const Eigen::Ref<const Vec>& v) {
  robot_.update(q, v);
  contacts_.update(robot_, v);
  base_.compute(robot_, contacts_);
  return {base_.term.A, base_.term.lower};
}

int Kernel::nq() const { return robot_.model.nq; }
int Kernel::nv() const { return robot_.model.nv; }

std::vector<int> Kernel::joint_offsets() const {
  std::vector<int> out;
  for (std::size_t j = 1; j < robot_.model.joints.size(); ++j) {
    out.push_back(robot_.model.joints[j].idx_q());
    out.push_back(robot_.model.joints[j].idx_v());
  }
  return out;
}

}  // namespace wbc
