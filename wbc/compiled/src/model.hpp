#pragma once

// The robot model of the compiled step: Pinocchio's model and data (incomplete types here, see
// dynamics.hpp), M, M⁻¹, h, the frames and the CoM; its methods are in dynamics.cpp.
#include "common.hpp"
#include "dynamics.hpp"

namespace wbc {

// --------------------------------------------------------------------------- the model
// wbc.model.RobotModel.update and its frame accessors (world-aligned: LOCAL_WORLD_ALIGNED).
struct FrameSlot {
  std::size_t id = 0;  // Pinocchio's FrameIndex
  Mat J;               // 6 x nv
  Eigen::Matrix<double, 6, 1> velocity, drift;
  Mat3 R = Mat3::Identity();  // the placement in the world
  Vec3 p = Vec3::Zero();
  long stamp = -1;  // update count at which J, velocity, drift and the placement were computed
};

struct Robot {
  dynamics::ModelPtr model_ptr = dynamics::make_model();
  pinocchio::Model& model = *model_ptr;  // complete where Pinocchio's headers are included
  dynamics::DataPtr data;
  dynamics::DataPtr minv_data;  // M⁻¹'s own (dynamics::inverse_inertia)
  int nv = 0;                   // set by finalize
  std::vector<int> actuated;    // velocity index of each actuator
  Vec tau_min, tau_max;
  Mat M, Minv;
  Vec h;
  Vec bias;  // h + Σ Jᵀ F of commanded wrenches (wbc.tasks.base.TaskContext.bias)
  long updates = 0;
  long minv_stamp = -1;
  std::vector<FrameSlot> frames;
  std::vector<int> unactuated;  // the base rows of the equation of motion
  bool need_com = false;        // a CoM task reads the CoM terms (com, dcom, com_drift, Jcom)
  Vec3 com = Vec3::Zero(), dcom = Vec3::Zero(), com_drift = Vec3::Zero();
  Mat Jcom;

  void finalize();

  int na() const { return static_cast<int>(actuated.size()); }

  // RobotModel.update: one computeAllTerms pass, which also leaves the drift accelerations
  // (v̇ = 0) in data.a; the CoM drift J̇_com v from those (no second kinematics pass)
  void update(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& v);

  const Mat& M_inv(const Eigen::Ref<const Vec>& q);

  // the slot's J, velocity, drift and placement at the last update
  FrameSlot& frame(int slot);

  // only the slot's placement (no Jacobian) at the last update
  void placement(int slot, Mat3& R, Vec3& p) const;
};

}  // namespace wbc
