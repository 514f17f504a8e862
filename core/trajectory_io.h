// Trajectory CSV: one row per recorded sample; the columns and units are listed in
// docs/trajectory.md and by trajectory_csv_columns().
#pragma once

#include <iosfwd>
#include <string>
#include <vector>

#include "core/trajectory.h"

namespace sprawl {

struct CsvColumn {
  std::string name, unit;
};
std::vector<CsvColumn> trajectory_csv_columns();
void write_trajectory_csv(const Trajectory& tr, std::ostream& out);
// Reads what write_trajectory_csv wrote (samples only). Throws InputError naming the file.
Trajectory read_trajectory_csv(std::istream& in, const std::string& source);

}  // namespace sprawl
