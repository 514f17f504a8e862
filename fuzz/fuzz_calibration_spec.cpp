// A calibration spec (identify/calibrate.h, sprawl calibrate) with the CLI's parameter-path check.
#include "core/json_io.h"
#include "core/scenario_io.h"
#include "fuzz/fuzz_util.h"
#include "identify/calibrate.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  // cwd = the repository: base.design and table2.measured resolve as in data/calibration/joint.json
  (void)sprawl::identify::parse_calibration_spec(j, "data/calibration/fuzz.json",
                                                 [](const std::string& p) { sprawl::check_parameter_path(p, "spec"); });
})
