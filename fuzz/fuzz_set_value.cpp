// One --set PATH=VALUE argument applied to the default design.
#include "core/scenario_io.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  const auto set = sprawl::parse_set_argument(text);
  (void)sprawl::apply_overrides(sprawl::Scenario{}, {set});
})
