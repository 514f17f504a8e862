// RobotModel: the scenario compiled into what the multibody needs (derived, immutable).
// All vectors are in the body frame of core/scenario.h (origin between the middle hips,
// x forward, y left, z up) unless named otherwise.
#pragma once

#include <array>

#include <Eigen/Core>

#include "core/scenario.h"
#include "core/trajectory.h"

namespace sprawl {

struct LegModel {
  Eigen::Vector3d hip;     // hip pivot [m]
  Eigen::Vector3d dir;     // unit vector hip -> foot at the equilibrium angle, piston retracted
  Eigen::Vector3d axis;    // unit hip bending axis; a positive rotation swings the foot backward
  double theta = 0;        // sagittal leg angle from the body vertical, > 0 foot behind hip [rad]
  double length = 0;       // hip to foot-sphere centre, piston retracted: legs.length + the pair's offset [m]
  double splay = 0;        // lateral splay: legs.splay_deg + the pair's offset [rad]
  double hip_inertia = 0;  // the whole leg about its hip bending axis, piston retracted: pair_hip_inertia [kg*m^2]
  int tripod = 0;
};

struct RobotModel {
  Scenario scenario;
  std::array<LegModel, kLegs> legs;
  double base_mass = 0;          // body + battery [kg]
  Eigen::Vector3d base_com;      // [m]
  Eigen::Vector3d base_inertia;  // principal moments about base_com, body axes [kg*m^2]
                                 // (products of inertia from the battery offset are neglected)
  double link_mass = 0;          // hip link: the leg without the moving rod [kg]
  Eigen::Vector3d link_inertia;  // about the link COM, link axes (x, y across the leg, z along) [kg*m^2]
  double rod_mass = 0;           // the moving piston rod + foot [kg]
  Eigen::Vector3d rod_inertia;   // about its COM (the foot sphere centre) [kg*m^2]
  std::array<Eigen::Vector3d, kCorners> corners;  // body-corner sphere centres [m]
  Eigen::Vector3d tether_point;                   // rear centre of the body box [m]
  double total_mass = 0;                          // [kg]
  Eigen::Vector3d robot_com;                      // whole robot at rest, legs retracted [m]
};

// Leg angles from the common intersection point (paper, "Leg Orientation"): each leg's line of
// action passes through (x, z) in the sagittal projection; contralateral legs are equal. With
// per-pair hip heights (hips.<pair>_z_offset) every pair's line still passes through the same
// body-frame point: the pair's angle is atan2(x - hip_x, z - hip_z) from its own hip. The leg
// lengths and splay do not enter (the angle is the sagittal projection's).
std::array<double, 3> leg_angles_from_intersection(const Scenario& s);  // front, middle, rear [rad]

RobotModel compile_model(const Scenario& s);

}  // namespace sprawl
