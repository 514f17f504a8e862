// A measured-data file (identify/measured.h).
#include "core/json_io.h"
#include "identify/measured.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  const nlohmann::json j = sprawl::parse_json_text(text, "fuzz.json");
  (void)sprawl::identify::parse_measured(j, "fuzz.json", {});
})
