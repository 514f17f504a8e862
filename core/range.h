// Range: the admissible interval of a scenario number (used by every visit function).
#pragma once

namespace sprawl {

// Admissible range of a number. `lo_open`: lo excluded; `hi_open`: hi excluded.
struct Range {
  double lo = -1e300, hi = 1e300;
  bool lo_open = false, hi_open = false;
  static Range any() { return {}; }
  static Range positive() { return {0.0, 1e300, true, false}; }
  static Range non_negative() { return {0.0, 1e300, false, false}; }
  static Range open(double lo, double hi) { return {lo, hi, true, true}; }
  static Range closed(double lo, double hi) { return {lo, hi, false, false}; }
};

}  // namespace sprawl
