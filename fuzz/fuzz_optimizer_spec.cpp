// An optimizer spec (optimize/spec.h) with the CLI's parameter-path check.
#include "core/json_io.h"
#include "core/scenario_io.h"
#include "fuzz/fuzz_util.h"
#include "optimize/spec.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  (void)sprawl::opt::parse_spec(j, "data/optimize/fuzz.json",  // cwd = the repository: base.design resolves
                                [](const std::string& p) { sprawl::check_parameter_path(p, "spec"); });
})
