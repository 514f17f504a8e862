// A design file: core/json_io.h then scenario_from_json (core/scenario_io.h).
#include "core/json_io.h"
#include "core/scenario_io.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  (void)sprawl::scenario_from_json(j, "fuzz.json");
})
