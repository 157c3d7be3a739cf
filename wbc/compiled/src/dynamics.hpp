// Pinocchio's algorithms as the kernel calls them, behind plain functions (dynamics.cpp).
//
// The kernel's other translation units include only Pinocchio's model, data and spatial
// headers; the algorithms' templates are instantiated (header-only, a zig build) or declared
// extern and linked from the pin wheel's libpinocchio_default (a system compiler:
// PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION, wbc/compiled/toolchain.py) in dynamics.cpp alone.
#pragma once

#include <pinocchio/multibody.hpp>

#include <memory>

namespace wbc::dynamics {

using Model = pinocchio::Model;
using Data = pinocchio::Data;
using ConstVec = Eigen::Ref<const Eigen::VectorXd>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

std::unique_ptr<Data> make_data(const Model& model);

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

// C(q, v) (Christoffel: Ṁ − 2C skew-symmetric) and g(q)
const Eigen::MatrixXd& coriolis(const Model& model, Data& data, const ConstVec& q,
                                const ConstVec& v);
const Eigen::VectorXd& gravity(const Model& model, Data& data, const ConstVec& q);

// the centroidal momentum matrix A_g and its rate Ȧ_g, in data.Ag and data.dAg
void centroidal_map_rate(const Model& model, Data& data, const ConstVec& q, const ConstVec& v);

Eigen::VectorXd neutral(const Model& model);

}  // namespace wbc::dynamics
