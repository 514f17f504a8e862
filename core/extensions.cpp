#include "core/extensions.h"

namespace sprawl {

const std::vector<CandidateInfo>& candidate_registry() {
  // Bounds: the physically plausible range of each effect on this robot (docs/explain.md gives
  // the reasoning for each); log_scale where the range spans more than a decade.
  static const std::vector<CandidateInfo> reg = {
      {"tether_drag",
       "cable drag on the body's rear, F = -c v_filtered (paper, Body and Tether drag)",
       {{"c", "N*s/m", 0.0, 1.0, false}},
       {}},
      {"hip_tubing_drag",
       "angular drag of the pneumatic tubing at the hips: extra hip damping",
       {{"damping", "N*m*s/rad", 0.0, 1.5e-3, false}},
       {}},
      {"ground_compliance",
       "compliant treadmill belt in series with each foot contact",
       {{"stiffness", "N/m", 100.0, 2.0e4, true}},
       {{"damping", "stiffness", 0.01}}},
      {"valve_delay",
       "transport delay between the valve command and the pressure change",
       {{"delay", "s", 0.0, 0.025, false}},
       {}},
      {"pressure_asymmetry",
       "different fill and vent time constants (tau_vent = vent_ratio * tau)",
       {{"vent_ratio", "-", 0.25, 4.0, true}},
       {}},
      {"lateral_hip_flexure",
       "the hip flexure's lateral bending mode (0.39 N*m/rad in the paper)",
       {{"stiffness", "N*m/rad", 0.1, 3.0, true}},
       {{"damping", "stiffness", 4.6e-3}}},
      {"com_offset",
       "an error in the fore-aft location of the centre of mass",
       {{"dx", "m", -0.015, 0.015, false}},
       {}},
  };
  return reg;
}

const CandidateInfo* find_candidate(const std::string& id) {
  for (const CandidateInfo& c : candidate_registry())
    if (c.id == id) return &c;
  return nullptr;
}

}  // namespace sprawl
