// The CSV dialect of the DOE engine: comma-separated, RFC 4180 quoting ("a,b" and "" for a
// quote) within one line, a header row first. Reading also skips blank lines and lines that
// start with '#', and trims spaces around unquoted fields, so hand-written matrices are easy.
#pragma once

#include <string>
#include <vector>

namespace sprawl::doe {

struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  std::vector<int> row_lines;  // 1-based line of each row in the file, for messages
};

// Throws InputError(file, "line N", ...) for an unterminated quote or a row whose field count
// differs from the header's.
CsvTable parse_csv(const std::string& text, const std::string& file);

// A field as written: quoted when it holds a comma, a quote, a line break or edge spaces.
std::string csv_field(const std::string& value);

}  // namespace sprawl::doe
