#include "core/robot_model.h"

#include <cmath>

#include <Eigen/Geometry>

namespace sprawl {
namespace {

constexpr double kDeg = M_PI / 180.0;

double hip_x(const HipLayout& h, int pair) { return pair == 0 ? h.front_x : (pair == 1 ? h.middle_x : h.rear_x); }

// Solid box inertia about its centre [kg*m^2].
Eigen::Vector3d box_inertia(double m, double lx, double ly, double lz) {
  return {m * (ly * ly + lz * lz) / 12.0, m * (lx * lx + lz * lz) / 12.0, m * (lx * lx + ly * ly) / 12.0};
}

// Parallel-axis shift of diagonal moments by offset d (diagonal terms only).
Eigen::Vector3d shifted(const Eigen::Vector3d& I, double m, const Eigen::Vector3d& d) {
  return I + m * Eigen::Vector3d(d.y() * d.y() + d.z() * d.z(), d.x() * d.x() + d.z() * d.z(),
                                 d.x() * d.x() + d.y() * d.y());
}

}  // namespace

std::array<double, 3> leg_angles_from_intersection(const Scenario& s) {
  std::array<double, 3> out{};
  for (int pair = 0; pair < 3; ++pair) {
    const double dx = s.legs.intersection.x - hip_x(s.hips, pair);
    const double dz = s.legs.intersection.z - pair_hip_z(s.hips, pair);
    out[pair] = std::atan2(dx, dz);
  }
  return out;
}

RobotModel compile_model(const Scenario& s) {
  RobotModel m;
  m.scenario = s;
  std::array<double, 3> theta{};
  if (s.legs.geometry == "intersection") {
    theta = leg_angles_from_intersection(s);
  } else {
    theta = {s.legs.angles.front_deg * kDeg, s.legs.angles.middle_deg * kDeg, s.legs.angles.rear_deg * kDeg};
  }
  for (int i = 0; i < kLegs; ++i) {
    LegModel& leg = m.legs[i];
    const int pair = leg_pair(i), side = leg_side(i);
    leg.theta = theta[pair];
    leg.tripod = leg_tripod(i);
    leg.length = pair_leg_length(s.legs, pair);
    leg.hip_inertia = pair_hip_inertia(s.legs, s.piston.moving_mass, pair);
    leg.splay = pair_splay_deg(s.legs, pair) * kDeg;
    const double phi = leg.splay;
    leg.hip = {hip_x(s.hips, pair), side * s.hips.y, pair_hip_z(s.hips, pair)};
    // Sagittal angle theta, then splayed outward by phi: the projection keeps angle theta.
    leg.dir = Eigen::Vector3d(-std::sin(leg.theta) * std::cos(phi), side * std::sin(phi),
                              -std::cos(leg.theta) * std::cos(phi))
                  .normalized();
    const Eigen::Vector3d y = Eigen::Vector3d::UnitY();
    leg.axis = (y - y.dot(leg.dir) * leg.dir).normalized();
  }

  // Base = body box + battery block.
  const Body& b = s.body;
  const Battery& bat = s.battery;
  // extensions.com_offset: the body's own COM lies dx from where the design puts it (the
  // battery block stays where battery.x places it).
  const ComOffsetExt& off = s.extensions.com_offset;
  const Eigen::Vector3d body_com(b.com_x + (off.enabled ? off.dx : 0.0), 0.0, b.com_z);
  const Eigen::Vector3d bat_com(b.com_x + bat.x, 0.0, bat.z);
  m.base_mass = b.mass + bat.mass;
  m.base_com = (b.mass * body_com + bat.mass * bat_com) / m.base_mass;
  m.base_inertia = shifted(box_inertia(b.mass, b.length, b.width, b.height), b.mass, body_com - m.base_com);
  if (bat.mass > 0.0)
    m.base_inertia += shifted(box_inertia(bat.mass, bat.length, bat.width, bat.height), bat.mass, bat_com - m.base_com);

  // Leg: hip link (mass at com_distance) + rod (at the foot). legs.inertia is the whole leg of
  // length legs.length about the hip; the link's own moment about its COM is what remains
  // (validate_scenario keeps it > 0). A pair's length offset moves only the rod and foot out
  // along the leg (the link, its COM and own moment are the same on every leg), so that leg's
  // inertia about the hip is legs.inertia + rod_mass * (length^2 - legs.length^2).
  const Legs& l = s.legs;
  const double r_foot = s.contact.foot_radius;
  m.rod_mass = s.piston.moving_mass;
  const double rod_I = 0.4 * m.rod_mass * r_foot * r_foot;  // a solid sphere of the foot's radius
  m.rod_inertia = Eigen::Vector3d::Constant(rod_I);
  m.link_mass = l.mass;
  const double link_I = l.inertia - l.mass * l.com_distance * l.com_distance - m.rod_mass * l.length * l.length - rod_I;
  const double r_leg = 0.5 * s.piston.bore + 0.0005;  // slender leg: axial moment of a thin cylinder
  m.link_inertia = {link_I, link_I, std::max(0.5 * l.mass * r_leg * r_leg, 1e-12)};

  const double xf = b.box_x + 0.5 * b.length, xr = b.box_x - 0.5 * b.length;
  const double zc = b.box_z - 0.5 * b.height + s.contact.corner_radius;
  const double yc = 0.5 * b.width;
  m.corners = {Eigen::Vector3d(xf, yc, zc), Eigen::Vector3d(xf, -yc, zc), Eigen::Vector3d(xr, yc, zc),
               Eigen::Vector3d(xr, -yc, zc)};
  m.tether_point = {xr, 0.0, b.box_z};

  m.total_mass = m.base_mass + kLegs * (m.link_mass + m.rod_mass);
  Eigen::Vector3d moment = m.base_mass * m.base_com;
  for (const LegModel& leg : m.legs)
    moment += m.link_mass * (leg.hip + l.com_distance * leg.dir) + m.rod_mass * (leg.hip + leg.length * leg.dir);
  m.robot_com = moment / m.total_mass;
  return m;
}

}  // namespace sprawl
