// A trajectory CSV as `sprawl view` reads it (core/trajectory_io.h).
#include <sstream>

#include "core/trajectory_io.h"
#include "fuzz/fuzz_util.h"

SPRAWL_FUZZ_TARGET({
  std::istringstream in(text);
  (void)sprawl::read_trajectory_csv(in, "fuzz.csv");
})
