// Pinocchio's algorithms as the kernel calls them (dynamics.hpp).
#include "dynamics.hpp"

#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/centroidal.hpp>
#include <pinocchio/algorithm/compute-all-terms.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/algorithm/aba.hpp>

namespace wbc::dynamics {

std::unique_ptr<Data> make_data(const Model& model) { return std::make_unique<Data>(model); }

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

void centroidal_map_rate(const Model& model, Data& data, const ConstVec& q, const ConstVec& v) {
  pinocchio::computeCentroidalMapTimeVariation(model, data, q, v);
}

Eigen::VectorXd neutral(const Model& model) { return pinocchio::neutral(model); }

}  // namespace wbc::dynamics
