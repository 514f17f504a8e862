// Scenario: everything that describes one simulated robot and run, as plain structs.
//
// Units are SI throughout (angles that users type are in degrees and say so in the key name).
// Defaults are the paper's values where IMECE2004-62117 gives them (Table 1, eqs. 1-3, the
// hip and contact constants); every other default is an estimate, marked "estimated" in the
// field comment and justified in data/parameters.md.
//
// Each struct has one `visit` function that lists its fields with unit and admissible range.
// JSON reading, JSON writing, parameter paths (--set) and the parameter table are all
// generated from these visit functions, so there is one source of truth per field.
#pragma once

#include <string>
#include <vector>

#include "core/extensions.h"
#include "core/range.h"

namespace sprawl {

// Rigid body of the robot without legs (box). Body frame: x forward, y left, z up; origin at the
// midpoint between the two middle hips, z = 0 in the plane of the hips.
struct Body {
  double mass = 0.198;    // body without legs [kg]; estimated: 0.27 kg total (RHex01 Table I) - 6 x 12 g legs
  double length = 0.16;   // box length [m]; derived: 0.8 m/s = 5 body lengths/s (paper, introduction)
  double width = 0.06;    // box width [m]; estimated
  double height = 0.03;   // box height [m]; estimated
  double box_x = 0.0;     // box centre, body frame [m]; estimated (box centred on the middle hips)
  double box_z = 0.015;   // box centre above the hip plane [m]; estimated (hips at the lower edge)
  double com_x = -0.012;  // body COM, body frame [m]; estimated: "slightly behind the middle legs" (paper)
  double com_z = 0.015;   // body COM above the hip plane [m]; estimated (box centre)
};

struct HipLayout {
  double front_x = 0.055;  // front hips, body frame [m]; estimated
  double middle_x = 0.0;   // middle hips [m]; body-frame origin by definition
  double rear_x = -0.055;  // rear hips [m]; estimated
  double y = 0.03;         // half track at the hips [m]; estimated (half the box width)
  double z = 0.0;          // hip plane [m]; the body-frame origin by definition
  // Per-pair hip heights: each pair's hips sit this far above the hip plane `z` [m]. 0 = the
  // one plane of every design before them (bit-for-bit the same model). Estimated: the paper
  // gives no hip heights; a pair's hip must stay inside the body box's height (validate_scenario,
  // data/parameters.md).
  double front_z_offset = 0.0;
  double middle_z_offset = 0.0;
  double rear_z_offset = 0.0;
};

// Leg angles in the sagittal plane, from the body's vertical, positive = foot behind the hip.
struct LegAngles {
  double front_deg = -8.5;
  double middle_deg = 21.8;
  double rear_deg = 43.5;
};

// Common intersection point of the legs' lines of action, body frame (paper Figs. 7 and 8).
struct LegIntersection {
  double x = 0.04;  // [m] forward of the middle hips; estimated (calibration probe start point)
  double z = 0.10;  // [m] above the hip plane; estimated
};

// Per-pair differences from the legs' common values (both legs of a pair alike, the robot being
// left-right symmetric). 0 = the common value (bit-for-bit the same model as before they existed).
struct LegPair {
  double length_offset = 0.0;     // added to legs.length for this pair [m]; estimated (the paper does not
                                  // say the legs are equal); the moving rod and foot move out along the leg
  double splay_offset_deg = 0.0;  // added to legs.splay_deg for this pair [deg]; estimated
};

struct Legs {
  std::string geometry = "intersection";  // "intersection" or "angles"
  LegIntersection intersection;
  LegAngles angles;
  double splay_deg = 20.0;      // lateral splay of every leg from the sagittal plane [deg]; estimated
  double length = 0.065;        // hip to foot-sphere centre, piston retracted [m]; estimated (> 58 mm piston)
  double mass = 0.010;          // leg without the moving piston rod [kg]; estimated (12 g leg - 2 g rod)
  double com_distance = 0.030;  // hip to the leg's COM along the leg [m]; estimated
  double inertia = 2.8e-5;      // whole leg about the hip bending axis, retracted [kg*m^2]; derived from
                                // the 55 ms overshoot of the 0.094 N*m/rad leg (paper, "Leg stiffness")
  LegPair front, middle, rear;  // per-pair offsets from length and splay_deg
};

// Hip flexure, fore-aft bending (paper, "Legs - passive rotational elements").
struct Hip {
  double stiffness = 0.05;  // [N*m/rad], measured (paper)
  double damping = 2.3e-4;  // [N*m*s/rad], measured (paper)
};

// Festo piston (paper Table 1) with hard stops at both ends of the stroke.
struct Piston {
  double stroke = 0.020;          // [m], paper text
  double bore = 0.004;            // inner diameter [m], Table 1
  double spring_k = 55.0;         // return spring [N/m], Table 1
  double preload = 1.50;          // spring preload [N], Table 1
  double damping = 0.002;         // [N*s/m], Table 1
  double moving_mass = 0.002;     // rod + foot that slide [kg]; estimated (part of Table 1's 6 g)
  double stop_stiffness = 2.0e4;  // hard stop [N/m]; estimated ("stiff spring-dampers", paper)
  double stop_damping = 5.0;      // hard stop [N*s/m]; estimated
};

// First-order pressure model, paper eq. 2: tau*dp/dt + p = p0, p0 = p_max (valve on) or 0.
struct Pneumatics {
  double p_max = 3.0e5;  // effective gauge pressure at the piston [Pa]; estimated (supply is 689.5 kPa)
  double tau = 0.020;    // [s]; estimated (not in the paper)
};

// Open-loop square-wave valve drive; tripods A = L1,R2,L3 and B = R1,L2,R3 half a period apart.
struct Gait {
  double stride_period = 0.130;  // [s]; the paper's optimum (Fig. 4)
  double duty = 0.5;             // valve on-fraction [-]; estimated
};

struct Friction {
  std::string law = "regularized";   // "regularized" (ADAMS-style) or "stick_slip"
  double mu_s = 1.2;                 // static, paper
  double mu_d = 1.08;                // dynamic, paper
  double v_s = 0.3;                  // regularized: stiction transition slip speed [m/s]; estimated (probe)
  double v_t = 0.6;                  // regularized: friction transition slip speed (mu_d beyond) [m/s]; estimated
  double anchor_stiffness = 2000.0;  // stick-slip: tangential anchor spring [N/m]; estimated
  double anchor_damping = 2.0;       // stick-slip: tangential anchor damper [N*s/m]; estimated
};

// Penalty contact, paper eq. 3: Fn = k x^n + b xdot for x > 0.
struct Contact {
  double k = 62600.0;            // [N/m^n], paper (SI reading, see data/parameters.md)
  double n = 2.0;                // [-], paper
  double b = 10.0;               // [N*s/m], paper
  double ramp_depth = 2.0e-4;    // damping and friction ramp in over this penetration [m]; estimated
  double foot_radius = 0.004;    // [m]; estimated
  double corner_radius = 0.003;  // body-corner spheres [m]; estimated
  Friction friction;
};

// Tether drag, paper "Body and Tether drag": F = -c * v_filtered at the body's rear centre.
struct Tether {
  bool enabled = true;
  double c = 0.3;            // [N*s/m]; estimated
  double filter_tau = 0.13;  // first-order filter on the velocity [s]; estimated (one stride)
};

// Battery (and on-board electronics) as a block merged into the body.
struct Battery {
  double mass = 0.0;                                  // [kg]
  double x = 0.0;                                     // [m] forward of the body COM (body.com_x)
  double z = 0.04;                                    // block centre above the hip plane [m]; estimated (on the back)
  double length = 0.06, width = 0.04, height = 0.02;  // block size [m]; estimated
};

struct Ground {
  std::string shape = "plane";
  double incline_deg = 0.0;  // slope about the world y axis, positive = uphill for +x [deg]
  double step_x = 0.0;       // a step in the ground at world x = step_x [m] (flat ground only)
  double step_height = 0.0;  // its height, + up / - down for x > step_x; 0 = no step [m]
};

struct Environment {
  double gravity = 9.81;  // [m/s^2]
  Ground ground;
};

struct Simulation {
  double dt = 2.0e-4;           // [s]; chosen by the convergence study in docs/timestep.md
  double duration = 3.0;        // [s]
  double transient = 1.0;       // strides starting before this time are not analysed [s]
  int analysis_strides = 10;    // analyse at most the last N complete strides
  double record_rate = 1000.0;  // trajectory samples per second [Hz]
  int phase_bins = 0;           // phase-averaged traces in the summary, bins per stride: 0 (none) or
                                // 4..50 (core/metrics.h, "Phase-averaged traces")
  int seed = 0;                 // seeds the initial-state perturbation
  double perturbation = 0.0;    // std. dev. of the initial forward velocity [m/s]
  double drop_height = 0.002;   // feet start this far above the ground [m]
  double flip_deg = 60.0;       // |roll| or |pitch| beyond this ends the run as a flip [deg]
  double max_wall_s = 0.0;      // wall-clock limit of one run, 0 = none [s]; a run over it ends as
                                // "timeout" (machine-dependent: for studies, not for results)
  bool stability = false;       // also compute Floquet multipliers and disturbance rejection
  int disturbance_trials = 8;   // seeded disturbances when `stability` is on
  // "explicit": semi-implicit Euler, every force at (x_n, v_n) (the reference). "linearly_implicit":
  // the stiff force elements (piston hard stops, spring and damping along the prismatic joint;
  // foot contact normal; regularized friction's viscous branch) linearized in the velocities they
  // act on and integrated implicitly inside the step (docs/timestep.md, "Integrators").
  // "linearly_implicit_pistons": the same for the six piston rows only (spring, damping, hard
  // stops); the foot contact's normal and friction stay explicit. "cvode_bdf": SUNDIALS CVODE's
  // variable-order BDF with error control on the whole model's first-order ODE (Bullet's forward
  // dynamics, the pressures, the tether filters); `dt` then plays no part in the stepping.
  std::string integrator = "explicit";
  double rtol = 1e-4;  // cvode_bdf: relative tolerance of the local error test [-]; numerical setting
  double atol = 1e-6;  // cvode_bdf: absolute tolerance in the states' SI units (m, rad, m/s, rad/s, N*s;
                       // pressures per 1e5 Pa) [-]; numerical setting
};

// A pair's values (pair 0 front, 1 middle, 2 rear): the common value plus the pair's offset.
inline const LegPair& leg_pair_offsets(const Legs& l, int pair) {
  return pair == 0 ? l.front : (pair == 1 ? l.middle : l.rear);
}
inline double pair_leg_length(const Legs& l, int pair) { return l.length + leg_pair_offsets(l, pair).length_offset; }
// A pair's leg moment of inertia about its hip bending axis [kg*m^2]. legs.inertia is the whole leg's
// at legs.length; a pair's length offset moves only the rod and foot (mass rod_mass =
// piston.moving_mass [kg]) out along the leg, so the pair's is legs.inertia + rod_mass (L_pair^2 - L^2)
// (core/robot_model.cpp builds the multibody's link and rod to match).
inline double pair_hip_inertia(const Legs& l, double rod_mass, int pair) {
  const double L = l.length, Lp = pair_leg_length(l, pair);
  return l.inertia + rod_mass * (Lp * Lp - L * L);
}
inline double pair_splay_deg(const Legs& l, int pair) {
  return l.splay_deg + leg_pair_offsets(l, pair).splay_offset_deg;
}
inline double pair_hip_z(const HipLayout& h, int pair) {
  return h.z + (pair == 0 ? h.front_z_offset : (pair == 1 ? h.middle_z_offset : h.rear_z_offset));
}

struct Scenario {
  Body body;
  HipLayout hips;
  Legs legs;
  Hip hip;
  Piston piston;
  Pneumatics pneumatics;
  Gait gait;
  Contact contact;
  Tether tether;
  Battery battery;
  Environment environment;
  Simulation simulation;
  Extensions extensions;  // candidate model extensions, all off by default (core/extensions.h)
};

// ---- visit functions: the single list of fields --------------------------------------------
// V provides: num(key, double&, unit, Range), integer(key, int&, unit, Range),
// flag(key, bool&), choice(key, std::string&, {options}), obj(key, T&).

template <class V>
void visit(V& v, Body& b) {
  v.num("mass", b.mass, "kg", Range::positive());
  v.num("length", b.length, "m", Range::positive());
  v.num("width", b.width, "m", Range::positive());
  v.num("height", b.height, "m", Range::positive());
  v.num("box_x", b.box_x, "m", Range::any());
  v.num("box_z", b.box_z, "m", Range::any());
  v.num("com_x", b.com_x, "m", Range::any());
  v.num("com_z", b.com_z, "m", Range::any());
}
template <class V>
void visit(V& v, HipLayout& h) {
  v.num("front_x", h.front_x, "m", Range::any());
  v.num("middle_x", h.middle_x, "m", Range::any());
  v.num("rear_x", h.rear_x, "m", Range::any());
  v.num("y", h.y, "m", Range::positive());
  v.num("z", h.z, "m", Range::any());
  v.num("front_z_offset", h.front_z_offset, "m", {-0.05, 0.05, false, false});
  v.num("middle_z_offset", h.middle_z_offset, "m", {-0.05, 0.05, false, false});
  v.num("rear_z_offset", h.rear_z_offset, "m", {-0.05, 0.05, false, false});
}
template <class V>
void visit(V& v, LegAngles& a) {
  v.num("front_deg", a.front_deg, "deg", Range::open(-90, 90));
  v.num("middle_deg", a.middle_deg, "deg", Range::open(-90, 90));
  v.num("rear_deg", a.rear_deg, "deg", Range::open(-90, 90));
}
template <class V>
void visit(V& v, LegIntersection& p) {
  v.num("x", p.x, "m", Range::any());
  v.num("z", p.z, "m", Range::positive());
}
template <class V>
void visit(V& v, LegPair& p) {
  v.num("length_offset", p.length_offset, "m", {-0.05, 0.05, false, false});
  v.num("splay_offset_deg", p.splay_offset_deg, "deg", {-90, 90, false, false});
}
template <class V>
void visit(V& v, Legs& l) {
  v.choice("geometry", l.geometry, {"intersection", "angles"});
  v.obj("intersection", l.intersection);
  v.obj("angles", l.angles);
  v.num("splay_deg", l.splay_deg, "deg", {-80, 80, false, false});
  v.num("length", l.length, "m", Range::positive());
  v.num("mass", l.mass, "kg", Range::positive());
  v.num("com_distance", l.com_distance, "m", Range::non_negative());
  v.num("inertia", l.inertia, "kg*m^2", Range::positive());
  v.obj("front", l.front);
  v.obj("middle", l.middle);
  v.obj("rear", l.rear);
}
template <class V>
void visit(V& v, Hip& h) {
  v.num("stiffness", h.stiffness, "N*m/rad", Range::positive());
  v.num("damping", h.damping, "N*m*s/rad", Range::non_negative());
}
template <class V>
void visit(V& v, Piston& p) {
  v.num("stroke", p.stroke, "m", Range::positive());
  v.num("bore", p.bore, "m", Range::positive());
  v.num("spring_k", p.spring_k, "N/m", Range::non_negative());
  v.num("preload", p.preload, "N", Range::non_negative());
  v.num("damping", p.damping, "N*s/m", Range::non_negative());
  v.num("moving_mass", p.moving_mass, "kg", Range::positive());
  v.num("stop_stiffness", p.stop_stiffness, "N/m", Range::positive());
  v.num("stop_damping", p.stop_damping, "N*s/m", Range::non_negative());
}
template <class V>
void visit(V& v, Pneumatics& p) {
  v.num("p_max", p.p_max, "Pa", Range::non_negative());
  v.num("tau", p.tau, "s", Range::positive());
}
template <class V>
void visit(V& v, Gait& g) {
  v.num("stride_period", g.stride_period, "s", Range::positive());
  v.num("duty", g.duty, "-", Range::open(0.0, 1.0));
}
template <class V>
void visit(V& v, Friction& f) {
  v.choice("law", f.law, {"regularized", "stick_slip"});
  v.num("mu_s", f.mu_s, "-", Range::non_negative());
  v.num("mu_d", f.mu_d, "-", Range::non_negative());
  v.num("v_s", f.v_s, "m/s", Range::positive());
  v.num("v_t", f.v_t, "m/s", Range::positive());
  v.num("anchor_stiffness", f.anchor_stiffness, "N/m", Range::positive());
  v.num("anchor_damping", f.anchor_damping, "N*s/m", Range::non_negative());
}
template <class V>
void visit(V& v, Contact& c) {
  v.num("k", c.k, "N/m^n", Range::positive());
  v.num("n", c.n, "-", {1.0, 3.0, false, false});
  v.num("b", c.b, "N*s/m", Range::non_negative());
  v.num("ramp_depth", c.ramp_depth, "m", Range::non_negative());
  v.num("foot_radius", c.foot_radius, "m", Range::positive());
  v.num("corner_radius", c.corner_radius, "m", Range::positive());
  v.obj("friction", c.friction);
}
template <class V>
void visit(V& v, Tether& t) {
  v.flag("enabled", t.enabled);
  v.num("c", t.c, "N*s/m", Range::non_negative());
  v.num("filter_tau", t.filter_tau, "s", Range::positive());
}
template <class V>
void visit(V& v, Battery& b) {
  v.num("mass", b.mass, "kg", Range::non_negative());
  v.num("x", b.x, "m", Range::any());
  v.num("z", b.z, "m", Range::any());
  v.num("length", b.length, "m", Range::positive());
  v.num("width", b.width, "m", Range::positive());
  v.num("height", b.height, "m", Range::positive());
}
template <class V>
void visit(V& v, Ground& g) {
  v.choice("shape", g.shape, {"plane"});
  v.num("incline_deg", g.incline_deg, "deg", Range::open(-60, 60));
  v.num("step_x", g.step_x, "m", Range::any());
  v.num("step_height", g.step_height, "m", {-0.05, 0.05, false, false});
}
template <class V>
void visit(V& v, Environment& e) {
  v.num("gravity", e.gravity, "m/s^2", Range::non_negative());
  v.obj("ground", e.ground);
}
template <class V>
void visit(V& v, Simulation& s) {
  v.num("dt", s.dt, "s", {0.0, 0.01, true, false});
  v.num("duration", s.duration, "s", Range::positive());
  v.num("transient", s.transient, "s", Range::non_negative());
  v.integer("analysis_strides", s.analysis_strides, "-", {2, 1e6, false, false});
  v.num("record_rate", s.record_rate, "Hz", Range::positive());
  v.integer("phase_bins", s.phase_bins, "-", {0, 50, false, false});  // and not 1..3: scenario_io.cpp
  v.integer("seed", s.seed, "-", {0, 2147483647.0, false, false});
  v.num("perturbation", s.perturbation, "m/s", Range::non_negative());
  v.num("drop_height", s.drop_height, "m", Range::non_negative());
  v.num("flip_deg", s.flip_deg, "deg", {0, 180, true, false});
  v.num("max_wall_s", s.max_wall_s, "s", Range::non_negative());
  v.flag("stability", s.stability);
  v.integer("disturbance_trials", s.disturbance_trials, "-", {0, 1000, false, false});
  v.choice("integrator", s.integrator, {"explicit", "linearly_implicit", "linearly_implicit_pistons", "cvode_bdf"});
  v.num("rtol", s.rtol, "-", {1e-10, 0.1, false, false});
  v.num("atol", s.atol, "-", {1e-14, 1e-2, false, false});
}
template <class V>
void visit(V& v, Scenario& s) {
  v.obj("body", s.body);
  v.obj("hips", s.hips);
  v.obj("legs", s.legs);
  v.obj("hip", s.hip);
  v.obj("piston", s.piston);
  v.obj("pneumatics", s.pneumatics);
  v.obj("gait", s.gait);
  v.obj("contact", s.contact);
  v.obj("tether", s.tether);
  v.obj("battery", s.battery);
  v.obj("environment", s.environment);
  v.obj("simulation", s.simulation);
  v.obj("extensions", s.extensions);
}

}  // namespace sprawl
