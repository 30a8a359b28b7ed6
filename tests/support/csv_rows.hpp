#pragma once
// Splits the CSV printed by `granular` into rows of cells, skipping the
// "# units:" comment line and blank lines (the library's own reader).
#include <stdexcept>
#include <string>
#include <vector>

#include "granular/compare/base/table.hpp"

namespace granular::test {

inline std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  return compare::split_csv(text);
}

/// The cell of row r (0: the header) in the named column; throws (so the
/// calling test fails) when the table has no such column.
inline std::string csv_cell(const std::vector<std::vector<std::string>>& rows, std::size_t r,
                            const std::string& column) {
  for (std::size_t c = 0; c < rows.at(0).size(); ++c)
    if (rows[0][c] == column) return rows.at(r).at(c);
  throw std::out_of_range("no column " + column);
}

}  // namespace granular::test
