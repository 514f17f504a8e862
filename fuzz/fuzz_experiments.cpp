// An experiments file (core/measured.h parse_experiment_plan; `sprawl synth --experiments`).
#include "core/json_io.h"
#include "core/measured.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  (void)sprawl::parse_experiment_plan(j, "fuzz.json");
})
