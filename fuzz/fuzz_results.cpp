// A study's results table as `sprawl analyze` reads it (doe/analysis.h).
#include "core/json_io.h"
#include "doe/analysis.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  (void)sprawl::doe::analyze(j, "speed");
})
