#include "physics_bullet/stride_map.h"

#include <cmath>

#include <Eigen/Geometry>

#include "core/error.h"

namespace sprawl {
namespace {

Eigen::Quaterniond quat_of(const SimState& st) {
  return Eigen::Quaterniond(st.quat[0], st.quat[1], st.quat[2], st.quat[3]).normalized();
}

// Z-Y-X angles (yaw, y-angle, roll) of a rotation.
Eigen::Vector3d zyx(const Eigen::Matrix3d& R) {
  return {std::atan2(R(1, 0), R(0, 0)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)), std::atan2(R(2, 1), R(2, 2))};
}

}  // namespace

Eigen::VectorXd reduce_state(const SimState& st) {
  Eigen::VectorXd r(kReducedDim);
  const Eigen::Matrix3d R = quat_of(st).toRotationMatrix();
  const Eigen::Vector3d a = zyx(R);
  const Eigen::Matrix3d heading_T = Eigen::AngleAxisd(-a[0], Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d v = heading_T * Eigen::Vector3d(st.vel[0], st.vel[1], st.vel[2]);
  const Eigen::Vector3d w = R.transpose() * Eigen::Vector3d(st.omega[0], st.omega[1], st.omega[2]);
  const Eigen::Vector3d tv = heading_T * Eigen::Vector3d(st.tether_vx, st.tether_vy, 0.0);
  int k = 0;
  r[k++] = st.pos[2];
  r[k++] = a[2];
  r[k++] = a[1];
  for (int i = 0; i < 3; ++i) r[k++] = v[i];
  for (int i = 0; i < 3; ++i) r[k++] = w[i];
  for (int i = 0; i < 2 * kLegs; ++i) r[k++] = st.q[i];
  for (int i = 0; i < 2 * kLegs; ++i) r[k++] = st.qd[i];
  for (int i = 0; i < kLegs; ++i) r[k++] = st.pressure[i];
  r[k++] = tv[0];
  r[k++] = tv[1];
  return r;
}

SimState expand_state(const Eigen::VectorXd& r, const SimState& reference) {
  SimState st = reference;
  const double yaw = zyx(quat_of(reference).toRotationMatrix())[0];
  const Eigen::Matrix3d heading = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  int k = 0;
  st.pos[2] = r[k++];
  const double roll = r[k++], ang_y = r[k++];
  const Eigen::Quaterniond q = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(ang_y, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX());
  st.quat = {q.w(), q.x(), q.y(), q.z()};
  const Eigen::Vector3d v = heading * Eigen::Vector3d(r[k], r[k + 1], r[k + 2]);
  k += 3;
  const Eigen::Vector3d w = q.toRotationMatrix() * Eigen::Vector3d(r[k], r[k + 1], r[k + 2]);
  k += 3;
  for (int i = 0; i < 3; ++i) {
    st.vel[i] = v[i];
    st.omega[i] = w[i];
  }
  for (int i = 0; i < 2 * kLegs; ++i) st.q[i] = r[k++];
  for (int i = 0; i < 2 * kLegs; ++i) st.qd[i] = r[k++];
  for (int i = 0; i < kLegs; ++i) st.pressure[i] = r[k++];
  const Eigen::Vector3d tv = heading * Eigen::Vector3d(r[k], r[k + 1], 0.0);
  st.tether_vx = tv[0];
  st.tether_vy = tv[1];
  return st;
}

std::vector<std::string> reduced_names() {
  std::vector<std::string> n = {"z",          "roll",         "pitch",        "v_forward",   "v_lateral",
                                "v_vertical", "omega_x_body", "omega_y_body", "omega_z_body"};
  const char* legs[kLegs] = {"L1", "R1", "L2", "R2", "L3", "R3"};
  for (const char* kind : {"hip_q_", "rod_x_"})
    for (const char* l : legs) n.push_back(std::string(kind) + l);
  for (const char* kind : {"hip_qd_", "rod_xd_"})
    for (const char* l : legs) n.push_back(std::string(kind) + l);
  for (const char* l : legs) n.push_back(std::string("pressure_") + l);
  n.push_back("tether_v_forward");
  n.push_back("tether_v_lateral");
  return n;
}

Eigen::VectorXd reduced_steps() {
  // The map is only piecewise smooth: contacts start and end on the step grid, so a perturbation
  // far below the state change of one time step sees that quantisation, not the derivative
  // (measured: steps 100x smaller left the fixed-point residual at ~300 steps and moved the
  // largest multiplier from 0.90 to 1.89 on the same gait). These steps are about 1 % of each
  // quantity's range over a stride.
  Eigen::VectorXd h(kReducedDim);
  int k = 0;
  h[k++] = 1e-4;                                   // z [m]
  h[k++] = 1e-3;                                   // roll [rad]
  h[k++] = 1e-3;                                   // pitch [rad]
  for (int i = 0; i < 3; ++i) h[k++] = 1e-3;       // velocity [m/s]
  for (int i = 0; i < 3; ++i) h[k++] = 1e-2;       // angular velocity [rad/s]
  for (int i = 0; i < kLegs; ++i) h[k++] = 1e-3;   // hip angles [rad]
  for (int i = 0; i < kLegs; ++i) h[k++] = 1e-5;   // rod extensions [m]
  for (int i = 0; i < kLegs; ++i) h[k++] = 1e-2;   // hip rates [rad/s]
  for (int i = 0; i < kLegs; ++i) h[k++] = 1e-3;   // rod rates [m/s]
  for (int i = 0; i < kLegs; ++i) h[k++] = 100.0;  // pressures [Pa]
  h[k++] = 1e-3;                                   // tether filter [m/s]
  h[k++] = 1e-3;
  return h;
}

StrideMap::StrideMap(const RobotModel& model) : model_(model) {
  const double ratio = model.scenario.gait.stride_period / model.scenario.simulation.dt;
  steps_ = std::lround(ratio);
  if (std::abs(ratio - steps_) > 1e-6 * ratio)
    throw InputError("design", "gait.stride_period",
                     "the stroboscopic map needs a stride period that is a whole number of time steps; got " +
                         std::to_string(model.scenario.gait.stride_period) + " s with dt " +
                         std::to_string(model.scenario.simulation.dt) + " s");
}

SimState StrideMap::settle(int strides) const {
  RobotSim rs(model_);
  for (long n = 0; n < strides * steps_; ++n) rs.step();
  return rs.state();
}

SimState StrideMap::advance(const SimState& start) const {
  RobotSim rs(model_);
  rs.set_state(start);
  for (long n = 0; n < steps_; ++n) rs.step();
  return rs.state();
}

Eigen::VectorXd StrideMap::operator()(const Eigen::VectorXd& r, const SimState& reference) const {
  return reduce_state(advance(expand_state(r, reference)));
}

}  // namespace sprawl
