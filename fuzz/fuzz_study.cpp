// A study file (doe/study.h) with the CLI's parameter-path check.
#include "core/json_io.h"
#include "core/scenario_io.h"
#include "doe/study.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  (void)sprawl::doe::parse_study(j, "data/studies/fuzz.json",  // cwd = the repository: base.design resolves
                                 [](const std::string& p) { sprawl::check_parameter_path(p, "study"); });
})
