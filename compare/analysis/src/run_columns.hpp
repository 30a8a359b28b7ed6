#pragma once
// The key that every per-run table of a result directory starts with
// (method, e, nu): its columns and its cells defined once, so that the tables
// of result_tables.cpp and structure_factor_tables.cpp name and fill them alike.
#include <initializer_list>
#include <string>
#include <vector>

#include "granular/compare/base/table.hpp"
#include "granular/compare/harness/results.hpp"

namespace granular::compare::detail {

/// {"method", "", ""}, {"e", "1", ""}, {"nu", "1", ""}, then `rest`.
inline std::vector<Column> run_columns(std::initializer_list<Column> rest) {
  std::vector<Column> cols = {{"method", "", ""}, {"e", "1", ""}, {"nu", "1", ""}};
  cols.insert(cols.end(), rest);
  return cols;
}

/// The cells of that key for a run of method `m` at point `p`, then `rest`.
inline std::vector<Cell> run_cells(Method m, const Point& p, std::initializer_list<Cell> rest = {}) {
  std::vector<Cell> row = {std::string(method_name(m)), p.e, p.nu};
  row.insert(row.end(), rest);
  return row;
}

}  // namespace granular::compare::detail
