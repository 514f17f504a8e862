// Candidate model extensions (the explain workflow, docs/explain.md): pieces of physics the
// baseline model leaves out, each OFF by default, each set by the parameter paths
// `extensions.<id>.<param>` like any other field of the scenario.
//
// Adding a candidate is one struct here (its fields and visit function), one entry in
// `candidate_registry()` (core/extensions.cpp: id, description, the parameters explain fits,
// their bounds), and the few lines in physics_bullet/robot_sim.cpp (or core/robot_model.cpp)
// that apply it when `enabled`. Units SI.
#pragma once

#include <string>
#include <vector>

#include "core/range.h"

namespace sprawl {

// A second cable drag on the body's rear centre, the paper's "Body and Tether drag" law
// F = -c v_filtered (horizontal body velocity through a first-order filter). The same law as
// the `tether` the model already has, as a separate, self-contained term: a baseline without a
// tether (tether.enabled = false) plus this candidate is the paper's model with its tether.
struct TetherDragExt {
  bool enabled = false;
  double c = 0.3;            // [N*s/m]
  double filter_tau = 0.13;  // [s] (one stride, as tether.filter_tau)
};

// Angular drag of the pneumatic tubing that runs past each hip (paper, Discussion: "the angular
// drag of the pneumatic tubing ... was not included"): extra viscous damping on every hip's
// fore-aft bending, tau = -damping * qdot.
struct HipTubingDragExt {
  bool enabled = false;
  double damping = 2.3e-4;  // [N*m*s/rad] extra, on top of hip.damping
};

// A compliant treadmill belt under the feet: a massless spring-damper (stiffness, damping) in
// series with each foot's eq. 3 contact. The normal force F satisfies k x_c^n = k_belt x_belt,
// x_c + x_belt = the total penetration (solved in closed form for n = 2, by Newton otherwise);
// the two dampers act in series too (b_eff = b b_belt / (b + b_belt)). Feet only: the body
// corners touch the belt's edge frame.
struct GroundComplianceExt {
  bool enabled = false;
  double stiffness = 2000.0;  // [N/m]
  double damping = 20.0;      // [N*s/m]
};

// A transport delay between the valve command and the start of the pressure rise: the supply
// reaches the piston `delay` after the valve opens, while venting starts at the command (the
// exhaust is at the valve). A delay of both edges alike would only shift the periodic gait in
// time and change no stride metric.
struct ValveDelayExt {
  bool enabled = false;
  double delay = 0.010;  // [s]
};

// Different fill and vent time constants (what a compressible-flow model of the valve and
// tubing changes, eq. 2's single tau split in two): tau_fill = pneumatics.tau,
// tau_vent = vent_ratio * pneumatics.tau.
struct PressureAsymmetryExt {
  bool enabled = false;
  double vent_ratio = 2.0;  // [-]
};

// The hip flexure's second bending mode (paper, "Legs - passive rotational elements": lateral
// stiffness 0.39 N*m/rad): a revolute joint at each hip about the axis normal to the leg and to
// the fore-aft bending axis, with a spring-damper; the baseline holds it rigid.
struct LateralHipFlexureExt {
  bool enabled = false;
  double stiffness = 0.39;  // [N*m/rad], paper
  double damping = 1.8e-3;  // [N*m*s/rad]; estimated: hip.damping/hip.stiffness = 4.6e-3 s times 0.39
};

// An error in the fore-aft location of the centre of mass: body.com_x + dx.
struct ComOffsetExt {
  bool enabled = false;
  double dx = 0.005;  // [m], + forward
};

struct Extensions {
  TetherDragExt tether_drag;
  HipTubingDragExt hip_tubing_drag;
  GroundComplianceExt ground_compliance;
  ValveDelayExt valve_delay;
  PressureAsymmetryExt pressure_asymmetry;
  LateralHipFlexureExt lateral_hip_flexure;
  ComOffsetExt com_offset;
};

template <class V>
void visit(V& v, TetherDragExt& e) {
  v.flag("enabled", e.enabled);
  v.num("c", e.c, "N*s/m", Range::non_negative());
  v.num("filter_tau", e.filter_tau, "s", Range::positive());
}
template <class V>
void visit(V& v, HipTubingDragExt& e) {
  v.flag("enabled", e.enabled);
  v.num("damping", e.damping, "N*m*s/rad", Range::non_negative());
}
template <class V>
void visit(V& v, GroundComplianceExt& e) {
  v.flag("enabled", e.enabled);
  v.num("stiffness", e.stiffness, "N/m", Range::positive());
  v.num("damping", e.damping, "N*s/m", Range::positive());
}
template <class V>
void visit(V& v, ValveDelayExt& e) {
  v.flag("enabled", e.enabled);
  v.num("delay", e.delay, "s", {0.0, 0.1, false, false});
}
template <class V>
void visit(V& v, PressureAsymmetryExt& e) {
  v.flag("enabled", e.enabled);
  v.num("vent_ratio", e.vent_ratio, "-", {0.05, 20.0, false, false});
}
template <class V>
void visit(V& v, LateralHipFlexureExt& e) {
  v.flag("enabled", e.enabled);
  v.num("stiffness", e.stiffness, "N*m/rad", Range::positive());
  v.num("damping", e.damping, "N*m*s/rad", Range::non_negative());
}
template <class V>
void visit(V& v, ComOffsetExt& e) {
  v.flag("enabled", e.enabled);
  v.num("dx", e.dx, "m", {-0.05, 0.05, false, false});
}
template <class V>
void visit(V& v, Extensions& x) {
  v.obj("tether_drag", x.tether_drag);
  v.obj("hip_tubing_drag", x.hip_tubing_drag);
  v.obj("ground_compliance", x.ground_compliance);
  v.obj("valve_delay", x.valve_delay);
  v.obj("pressure_asymmetry", x.pressure_asymmetry);
  v.obj("lateral_hip_flexure", x.lateral_hip_flexure);
  v.obj("com_offset", x.com_offset);
}

// One parameter that explain fits: its path under extensions.<id>., bounds and how to search.
struct CandidateParam {
  std::string name;  // e.g. "delay" -> extensions.valve_delay.delay
  std::string unit;
  double lo = 0, hi = 0;   // search bounds
  bool log_scale = false;  // search log(value) (bounds span decades)
};

struct CandidateInfo {
  std::string id;           // extensions.<id>
  std::string description;  // one line, for reports
  std::vector<CandidateParam> fitted;
  // Parameters coupled to a fitted one while fitting: `param` = factor * `of`, e.g. the lateral
  // flexure's damping proportional to its stiffness. Empty for most.
  struct Coupling {
    std::string param, of;
    double factor = 1;
  };
  std::vector<Coupling> coupled;
};

// Every candidate, in a fixed order (the order of reports).
const std::vector<CandidateInfo>& candidate_registry();
const CandidateInfo* find_candidate(const std::string& id);

}  // namespace sprawl
