#pragma once
// A result table with named, unit-carrying columns, rendered as an aligned
// terminal table, CSV or JSON. CSV and JSON print every double with the
// shortest representation that reads back to the same value.
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace granular::compare {

enum class Format { Table, Csv, Json };

/// "table" | "csv" | "json"; throws std::invalid_argument otherwise.
Format parse_format(std::string_view name);

struct Column {
  std::string name;  ///< machine name, e.g. "a2_hs"
  std::string unit;  ///< e.g. "1" (dimensionless), "m sigma^2/t^2", "1/t", "s"
  std::string description;
};

using Cell = std::variant<double, std::int64_t, std::string>;

class Table {
 public:
  Table(std::string name, std::vector<Column> columns);
  void add_row(std::vector<Cell> row);  ///< row.size() must equal the column count
  const std::string& name() const noexcept { return name_; }
  const std::vector<Column>& columns() const noexcept { return columns_; }
  const std::vector<std::vector<Cell>>& rows() const noexcept { return rows_; }

  /// Aligned text: header, a units line, then rows (6 significant digits).
  std::string to_text() const;
  /// CSV: a "# units:" comment line, the header of column names, then rows.
  std::string to_csv() const;
  /// JSON object {"table", "columns":[{name,unit,description}], "rows":[{name: value}]}.
  std::string to_json() const;
  std::string render(Format f) const;

 private:
  std::string name_;
  std::vector<Column> columns_;
  std::vector<std::vector<Cell>> rows_;
};

/// Rows of cells of a CSV written by Table::to_csv (the "# units:" comment
/// and blank lines skipped; no quoted commas in the cells read this way).
std::vector<std::vector<std::string>> split_csv(const std::string& text);

/// Shortest round-trip decimal form of x ("nan", "inf", "-inf" for non-finite):
/// core::shortest, the form every error message uses too.
std::string format_double(double x);

}  // namespace granular::compare
