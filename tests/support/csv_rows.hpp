#pragma once
// Splits the CSV printed by `granular` into rows of cells, skipping the
// "# units:" comment line and blank lines (the library's own reader).
#include <string>
#include <vector>

#include "granular/compare/table.hpp"

namespace granular::test {

inline std::vector<std::vector<std::string>> csv_rows(const std::string& text) {
  return compare::split_csv(text);
}

}  // namespace granular::test
