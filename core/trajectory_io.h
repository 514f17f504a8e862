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
// The samples as one row-major table of doubles, samples.size() rows by
// trajectory_csv_columns().size() columns in that order, at full precision (the Python module's
// trajectory array).
std::vector<double> trajectory_table(const std::vector<Sample>& samples);
// Reads what write_trajectory_csv wrote (samples only). Throws InputError naming the file.
Trajectory read_trajectory_csv(std::istream& in, const std::string& source);

}  // namespace sprawl
