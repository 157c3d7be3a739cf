// Pinocchio's algorithms as the kernel calls them (dynamics.hpp).
#include "dynamics.hpp"
#include "model.hpp"

#include <pinocchio/multibody.hpp>

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>

namespace wbc::dynamics {

void ModelDeleter::operator()(Model* model) const { delete model; }
void DataDeleter::operator()(Data* data) const { delete data; }
ModelPtr make_model() { return ModelPtr(new Model()); }
DataPtr make_data(const Model& model) { return DataPtr(new Data(model)); }
int nv(const Model& model) { return model.nv; }

void update(const Model& model, Data& data, const ConstVec& q, const ConstVec& v, bool com) {
  pinocchio::computeAllTerms(model, data, q, v);
  if (com) pinocchio::centerOfMass(model, data, pinocchio::ACCELERATION, true);
  pinocchio::updateFramePlacements(model, data);
}

void inverse_inertia(const Model& model, Data& data, const ConstVec& q) {
  thread_local Eigen::VectorXd zero;
  zero.setZero(model.nv);
  // Eigen::Ref arguments: the types libpinocchio_default instantiates aba for
  const ConstVec v(zero), tau(zero);
  pinocchio::aba(model, data, q, v, tau, pinocchio::Convention::WORLD);
  pinocchio::computeMinverse(model, data);
}

void frame_terms(const Model& model, Data& data, pinocchio::FrameIndex frame, Eigen::MatrixXd& J,
                 Vec6& velocity, Vec6& drift) {
  // the type libpinocchio_default instantiates getFrameJacobian for
  thread_local pinocchio::Data::Matrix6x J6;
  J6.setZero(6, model.nv);
  pinocchio::getFrameJacobian(model, data, frame, pinocchio::LOCAL_WORLD_ALIGNED, J6);
  J = J6;
  velocity = pinocchio::getFrameVelocity(model, data, frame, pinocchio::LOCAL_WORLD_ALIGNED)
                 .toVector();
  drift = pinocchio::getFrameClassicalAcceleration(model, data, frame,
                                                   pinocchio::LOCAL_WORLD_ALIGNED)
              .toVector();
}

const Eigen::MatrixXd& coriolis(const Model& model, Data& data, const ConstVec& q,
                                const ConstVec& v) {
  return pinocchio::computeCoriolisMatrix(model, data, q, v);
}

const Eigen::VectorXd& gravity(const Model& model, Data& data, const ConstVec& q) {
  return pinocchio::computeGeneralizedGravity(model, data, q);
}

void frame_placement(const Data& data, pinocchio::FrameIndex frame, Eigen::Matrix3d& R,
                     Eigen::Vector3d& p) {
  R = data.oMf[frame].rotation();
  p = data.oMf[frame].translation();
}

void com_terms(const Data& data, Eigen::Vector3d& c, Eigen::Vector3d& dc, Eigen::Vector3d& drift,
               Eigen::MatrixXd& J) {
  c = data.com[0];
  dc = data.vcom[0];
  drift = data.acom[0];
  J = data.Jcom;
}

void centroidal_map_rate(const Model& model, Data& data, const ConstVec& q, const ConstVec& v,
                         Eigen::MatrixXd& Ag, Eigen::MatrixXd& dAg) {
  pinocchio::computeCentroidalMapTimeVariation(model, data, q, v);
  Ag = data.Ag;
  dAg = data.dAg;
}

Eigen::VectorXd neutral(const Model& model) { return pinocchio::neutral(model); }

}  // namespace wbc::dynamics

// ------------------------------------------------------------------- Robot (model.hpp)
namespace wbc {

void Robot::finalize() {
  nv = model.nv;
  data = dynamics::make_data(model);
  minv_data = dynamics::make_data(model);
  M = Mat::Zero(nv, nv);
  Minv = Mat::Zero(nv, nv);
  h = Vec::Zero(nv);
  bias = Vec::Zero(nv);
  Jcom = Mat::Zero(3, nv);
}

void Robot::update(const Eigen::Ref<const Vec>& q, const Eigen::Ref<const Vec>& v) {
  dynamics::update(model, *data, q, v, need_com);
  M = data->M.selfadjointView<Eigen::Upper>();  // Pinocchio fills the upper triangle
  h = data->nle;
  bias = h;  // the tasks' commanded wrenches are added by the step (Task::add_generalized_force)
  if (need_com) dynamics::com_terms(*data, com, dcom, com_drift, Jcom);
  ++updates;
}

const Mat& Robot::M_inv(const Eigen::Ref<const Vec>& q) {
  if (minv_stamp != updates) {
    dynamics::inverse_inertia(model, *minv_data, q);
    Minv = minv_data->Minv.selfadjointView<Eigen::Upper>();
    minv_stamp = updates;
  }
  return Minv;
}

FrameSlot& Robot::frame(int slot) {
  FrameSlot& f = frames[slot];
  if (f.stamp != updates) {
    dynamics::frame_terms(model, *data, f.id, f.J, f.velocity, f.drift);
    dynamics::frame_placement(*data, f.id, f.R, f.p);
    f.stamp = updates;
  }
  return f;
}

void Robot::placement(int slot, Mat3& R, Vec3& p) const {
  dynamics::frame_placement(*data, frames[slot].id, R, p);
}

}  // namespace wbc
