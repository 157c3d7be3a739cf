// Pinocchio's algorithms as the kernel calls them, behind plain functions (dynamics.cpp).
//
// Only Pinocchio's forward declarations are here: its model, data and spatial headers cost
// ~10 s and ~0.4 GB in every translation unit that includes them, so the units that do not
// build the model or read its data (the QPs, the OSC, most tasks, the bindings) see Model and
// Data as incomplete types, owned through `ModelPtr` and `DataPtr`. The algorithms' templates
// are instantiated (header-only, a zig build) or declared extern and linked from the pin
// wheel's libpinocchio_default (a system compiler: PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION,
// wbc/compiled/toolchain.py) in dynamics.cpp alone.
#pragma once

#include <pinocchio/multibody/fwd.hpp>

#include <Eigen/Core>

#include <memory>

namespace wbc::dynamics {

using Model = pinocchio::Model;
using Data = pinocchio::Data;
using ConstVec = Eigen::Ref<const Eigen::VectorXd>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

struct ModelDeleter {
  void operator()(Model* model) const;
};
struct DataDeleter {
  void operator()(Data* data) const;
};
using ModelPtr = std::unique_ptr<Model, ModelDeleter>;
using DataPtr = std::unique_ptr<Data, DataDeleter>;

ModelPtr make_model();
DataPtr make_data(const Model& model);
int nv(const Model& model);

// wbc.model.RobotModel.update: computeAllTerms (M in the upper triangle, h = nle, the joint
// Jacobians, in data.a each joint's acceleration at v̇ = 0), then with `com` the CoM drift
// J̇_com v (data.acom[0]) from those, then the frame placements
void update(const Model& model, Data& data, const ConstVec& q, const ConstVec& v, bool com);

// M⁻¹ at q in data.Minv (upper triangle): an ABA pass (world convention, v = τ = 0), then
// computeMinverse from its factors; bit for bit the same as computeMinverse(model, data, q),
// whose variant with q the pin wheel's library does not instantiate (compiled here, it took
// 44 s and 1.7 GB). `data` is a Data of its own: ABA overwrites the kinematics `update` left.
void inverse_inertia(const Model& model, Data& data, const ConstVec& q);

// a frame's 6 × nv Jacobian J, spatial velocity J v and classical acceleration J̇ v (at
// v̇ = 0), world-aligned at the frame (LOCAL_WORLD_ALIGNED); after `update`
void frame_terms(const Model& model, Data& data, pinocchio::FrameIndex frame, Eigen::MatrixXd& J,
                 Vec6& velocity, Vec6& drift);

// a frame's placement in the world (R, p), after `update`
void frame_placement(const Data& data, pinocchio::FrameIndex frame, Eigen::Matrix3d& R,
                     Eigen::Vector3d& p);

// the CoM c, its velocity ċ, drift J̇_com v and Jacobian J_com (3 × nv), after `update` with com
void com_terms(const Data& data, Eigen::Vector3d& c, Eigen::Vector3d& dc, Eigen::Vector3d& drift,
               Eigen::MatrixXd& J);

// C(q, v) (Christoffel: Ṁ − 2C skew-symmetric) and g(q)
const Eigen::MatrixXd& coriolis(const Model& model, Data& data, const ConstVec& q,
                                const ConstVec& v);
const Eigen::VectorXd& gravity(const Model& model, Data& data, const ConstVec& q);

// the centroidal momentum matrix A_g and its rate Ȧ_g (6 × nv each)
void centroidal_map_rate(const Model& model, Data& data, const ConstVec& q, const ConstVec& v,
                         Eigen::MatrixXd& Ag, Eigen::MatrixXd& dAg);

Eigen::VectorXd neutral(const Model& model);

}  // namespace wbc::dynamics
