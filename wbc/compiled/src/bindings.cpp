// The Python module wbc.compiled._kernel: the bindings of Kernel (kernel.hpp).
#include "identity.hpp"
#include "kernel.hpp"
#include "tasks.hpp"

#include <pinocchio/config.hpp>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

namespace py = pybind11;

namespace {

using wbc::Vec;

// a NumPy view of a kernel buffer, kept alive by the kernel object `self`
py::array view(Vec& buffer, py::object self, bool writeable) {
  py::array_t<double> a({buffer.size()}, {sizeof(double)}, buffer.data(), self);
  if (!writeable)
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

// writable NumPy views of a force task's state (ForceTask.reset's attributes) and inputs
py::dict force_views(wbc::ForceTask& t, py::object self) {
  auto vec = [&](wbc::ForceTask::Vec6& x) {
    return py::array_t<double>({6}, {sizeof(double)}, x.data(), self);
  };
  wbc::ForceTask::State& s = t.state;
  py::dict out;
  out["in_force"] = py::array_t<bool>({6}, {sizeof(bool)}, s.in_force.data(), self);
  out["integral"] = vec(s.integral);
  out["switch_time"] = vec(s.switch_time);
  out["switch_force"] = vec(s.switch_force);
  out["desired"] = vec(s.desired);
  out["commanded"] = vec(s.commanded);
  out["measured"] = vec(s.measured);
  out["reference"] = vec(t.reference);
  out["reading"] = vec(t.reading);
  if (t.observer) {
    out["joint_torques"] = view(t.joint_torques, self, true);
    out["obs_started"] = view(s.obs_started, self, true);
    out["obs_integral"] = view(s.obs_integral, self, true);
    out["obs_r"] = view(s.obs_r, self, true);
    out["obs_p0"] = view(s.obs_p0, self, true);
    out["obs_state_term"] = view(s.obs_state_term, self, true);
  }
  return out;
}

}  // namespace


PYBIND11_MODULE(_kernel, m) {
  using wbc::Kernel;
  m.doc() = "The compiled control step of wbc (see wbc/compiled_step.py).";
  m.attr("source_sha256") = wbc::identity::source_sha256();  // of the sources it was built from
  m.attr("instruction_set") = wbc::identity::instruction_set();  // "baseline" or "native"
  m.attr("compiler") = wbc::identity::compiler();  // the toolchain family: gnu, clang or zig
#ifdef PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  // the algorithms are the pin wheel's libpinocchio_default: that version must be installed
  m.attr("pinocchio_version") = PINOCCHIO_VERSION;
#else
  m.attr("pinocchio_version") = "";  // header-only: Pinocchio's algorithms compiled in
#endif
  // the representations (representation.hpp) for the Python path's frame tasks and the tests:
  // (x, ẋ, E R_cᵀ J, E R_cᵀ J̇q̇ + D, x_d − x, σ) of position coordinates;
  // (x, ẋ, E J, E J̇q̇ − E Ḃ ẋ, e, ė) of Z-X-Z Euler angles, e and ė blended at gimbal lock;
  // the redundant representations' error
  m.def("position_coordinates",
        [](int kind, const wbc::Vec3& origin, const wbc::Mat3& axes, double eps,
           const wbc::Vec3& p, const wbc::Vec3& v, wbc::Mat J, wbc::Vec3 drift,
           const wbc::Vec3& x_desired) {
          const wbc::PositionCoordinates c{wbc::Coordinates(kind), origin, axes, eps};
          wbc::Vec3 x, xdot, sigma;
          c.map(p, v, J, drift, x, xdot, sigma);
          return py::make_tuple(x, xdot, J, drift, c.error(x_desired, x), sigma);
        });
  m.def("euler_zxz_terms",
        [](double eps, const wbc::Mat3& R, const wbc::Vec3& w, wbc::Mat J, wbc::Vec3 drift,
           const wbc::Vec3& x_desired, const wbc::Vec3& xdot_desired) {
          const wbc::OrientationRepresentation r{wbc::Representation::euler_zxz, eps};
          wbc::Vec3 x, xdot;
          r.map(R, w, J, drift, x, xdot);
          wbc::Vec3 e = r.error(x_desired, x), de = xdot_desired - xdot;
          r.blend_at_lock(x, e, de);
          return py::make_tuple(x, xdot, J, drift, e, de);
        });
  m.def("rotation_error", [](int kind, const wbc::Mat3& R_desired, const wbc::Mat3& R) {
    return wbc::OrientationRepresentation{wbc::Representation(kind), 0.05}.rotation_error(
        R_desired, R);
  });
  py::class_<Kernel>(m, "Kernel")
      .def(py::init<>())
      .def("add_joint", &Kernel::add_joint)
      .def("set_dynamics", &Kernel::set_dynamics)
      .def("set_inertia", &Kernel::set_inertia)
      .def("add_frame", &Kernel::add_frame)
      .def("set_actuators", &Kernel::set_actuators)
      .def("add_frame_task", &Kernel::add_frame_task)
      .def("set_position_setpoint", &Kernel::set_position_setpoint)
      .def("set_position_circle", &Kernel::set_position_circle)
      .def("set_orientation_fixed", &Kernel::set_orientation_fixed)
      .def("add_posture", &Kernel::add_posture)
      .def("set_posture_sample", &Kernel::set_posture_sample)
      .def("set_position_sample", &Kernel::set_position_sample)
      .def("set_orientation_sample", &Kernel::set_orientation_sample)
      .def("set_com_sample", &Kernel::set_com_sample)
      .def("set_position_waypoints", &Kernel::set_position_waypoints)
      .def("set_orientation_waypoints", &Kernel::set_orientation_waypoints)
      .def("set_com_waypoints", &Kernel::set_com_waypoints)
      .def("add_angular_momentum", &Kernel::add_angular_momentum)
      .def("set_momentum_sample", &Kernel::set_momentum_sample)
      .def("add_constant", &Kernel::add_constant)
      .def("add_joint_limits", &Kernel::add_joint_limits)
      .def("add_limit_margin", &Kernel::add_limit_margin)
      .def("add_torque_limits", &Kernel::add_torque_limits)
      .def("set_base", &Kernel::set_base)
      .def("add_point_contact", &Kernel::add_point_contact)
      .def("add_com", &Kernel::add_com)
      .def("set_com_reference", &Kernel::set_com_reference)
      .def("add_contact_wrench", &Kernel::add_contact_wrench)
      .def("set_contact_wrench_contacts", &Kernel::set_contact_wrench_contacts)
      .def("set_contact_state", &Kernel::set_contact_state)
      .def("set_constant", &Kernel::set_constant)
      .def("set_gains", &Kernel::set_gains)
      .def("set_weight", &Kernel::set_weight)
      .def("set_task_metric", &Kernel::set_task_metric)
      .def("set_frame_gate", &Kernel::set_frame_gate)
      .def("set_frame_task_axes", &Kernel::set_frame_task_axes)
      .def("set_frame_coordinates", &Kernel::set_frame_coordinates)
      .def("set_frame_representation", &Kernel::set_frame_representation)
      .def("set_angles_setpoint", &Kernel::set_angles_setpoint)
      .def("set_angles_sample", &Kernel::set_angles_sample)
      .def("set_angles_waypoints", &Kernel::set_angles_waypoints)
      .def("set_frame_integral", &Kernel::set_frame_integral)
      .def("frame_integral_state", &Kernel::frame_integral_state)
      .def("set_frame_integral_state", &Kernel::set_frame_integral_state)
      .def("add_force_task", &Kernel::add_force_task)
      .def("set_force_law", &Kernel::set_force_law)
      .def("set_force_sensor", &Kernel::set_force_sensor)
      .def("set_force_switching", &Kernel::set_force_switching)
      .def("set_force_observer", &Kernel::set_force_observer)
      .def("force_views",
           [](py::object self, int task) {
             return force_views(self.cast<Kernel&>().force_task(task), self);
           })
      .def("force_switches", &Kernel::force_switches)
      .def("set_formulation", &Kernel::set_formulation)
      .def("set_elimination", &Kernel::set_elimination)
      .def("set_active_set_steps", &Kernel::set_active_set_steps)
      .def("set_hierarchical", &Kernel::set_hierarchical)
      .def("set_osc", &Kernel::set_osc)
      .def_property_readonly("solver_calls", &Kernel::solver_calls)
      .def("set_external_solver", &Kernel::set_external_solver)
      .def("set_fallback_solver", &Kernel::set_fallback_solver)
      .def("set_torque_scale", &Kernel::set_torque_scale)
      .def("set_constant_force", &Kernel::set_constant_force)
      .def("hard_terms", &Kernel::hard_terms)
      .def("set_record", &Kernel::set_record)
      .def("recorded", [](const Kernel& k) {
        py::list out;
        for (const auto& p : k.recorded()) {
          py::dict d;
          d["level"] = p.level;
          d["H"] = p.H;
          d["g"] = p.g;
          d["A"] = p.A;
          d["b"] = p.b;
          d["C"] = p.C;
          d["l"] = p.l;
          d["u"] = p.u;
          d["y"] = p.y;
          out.append(d);
        }
        return out;
      })
      .def_property_readonly("failed_level", &Kernel::failed_level)
      .def_property_readonly("hard_inconsistent", &Kernel::hard_inconsistent)
      .def_property_readonly("active_bounds", &Kernel::active_bounds)
      .def("finalize", &Kernel::finalize)
      .def("step", &Kernel::step)
      .def("inputs",
           [](py::object self) {
             Kernel& k = self.cast<Kernel&>();
             return py::make_tuple(view(k.q_in(), self, true), view(k.v_in(), self, true));
           })
      .def("outputs",
           [](py::object self) {
             Kernel& k = self.cast<Kernel&>();
             return py::make_tuple(view(k.tau(), self, false), view(k.x(), self, false),
                                   view(k.info(), self, false));
           })
      .def("last_state",
           [](py::object self) {
             Kernel& k = self.cast<Kernel&>();
             return py::make_tuple(view(k.q_last(), self, false), view(k.v_last(), self, false));
           })
      .def_property_readonly("culprit", &Kernel::culprit)
      .def("model_terms", &Kernel::model_terms)
      .def("frame_terms", &Kernel::frame_terms)
      .def("task_terms", &Kernel::task_terms)
      .def("base_term", &Kernel::base_term)
      .def("joint_offsets", &Kernel::joint_offsets)
      .def("reset", &Kernel::reset)
      .def_property_readonly("nq", &Kernel::nq)
      .def_property_readonly("nv", &Kernel::nv);
}
