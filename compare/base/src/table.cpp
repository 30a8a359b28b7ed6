#include "granular/compare/base/table.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>

#include "granular/core/error.hpp"

namespace granular::compare {

Format parse_format(std::string_view name) {
  if (name == "table") return Format::Table;
  if (name == "csv") return Format::Csv;
  if (name == "json") return Format::Json;
  throw std::invalid_argument("format '" + std::string(name) + "' is not one of table, csv, json");
}

std::string format_double(double x) { return core::shortest(x); }

Table::Table(std::string name, std::vector<Column> columns)
    : name_(std::move(name)), columns_(std::move(columns)) {}

void Table::add_row(std::vector<Cell> row) {
  if (row.size() != columns_.size())
    throw std::invalid_argument("table '" + name_ + "': row has " + std::to_string(row.size()) +
                                " cells, expected " + std::to_string(columns_.size()));
  rows_.push_back(std::move(row));
}

namespace {
std::string short_text(const Cell& c) {
  if (const double* d = std::get_if<double>(&c)) {
    if (!std::isfinite(*d)) return format_double(*d);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.6g", *d);
    return buf;
  }
  if (const auto* i = std::get_if<std::int64_t>(&c)) return std::to_string(*i);
  return std::get<std::string>(c);
}
std::string exact_text(const Cell& c) {
  if (const double* d = std::get_if<double>(&c)) return format_double(*d);
  if (const auto* i = std::get_if<std::int64_t>(&c)) return std::to_string(*i);
  return std::get<std::string>(c);
}
// Terminal columns of UTF-8 text (one per code point: the tables' non-ASCII
// characters, ± and –, are one column wide but two or three bytes long).
std::size_t text_width(const std::string& s) {
  std::size_t n = 0;
  for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
  return n;
}
std::string csv_escape(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char ch : s) {
    if (ch == '"') out += '"';
    out += ch;
  }
  return out + "\"";
}
}  // namespace

std::string Table::to_text() const {
  // Numbers are right-aligned, text left-aligned; the units line is left out
  // when no column has a unit.
  const std::size_t nc = columns_.size();
  bool any_unit = false;
  for (const auto& c : columns_) any_unit = any_unit || !c.unit.empty();
  std::vector<std::vector<std::string>> cells;
  std::vector<bool> left(nc, false);
  for (const auto& r : rows_)
    for (std::size_t j = 0; j < nc; ++j)
      if (std::holds_alternative<std::string>(r[j])) left[j] = true;
  std::vector<std::string> head, units;
  for (const auto& c : columns_) {
    head.push_back(c.name);
    units.push_back("[" + c.unit + "]");
  }
  cells.push_back(head);
  if (any_unit) cells.push_back(units);
  for (const auto& r : rows_) {
    std::vector<std::string> line;
    for (const auto& c : r) line.push_back(short_text(c));
    cells.push_back(std::move(line));
  }
  std::vector<std::size_t> width(nc, 0);
  for (const auto& line : cells)
    for (std::size_t j = 0; j < nc; ++j) width[j] = std::max(width[j], text_width(line[j]));
  std::ostringstream os;
  for (const auto& line : cells) {
    std::string text;
    for (std::size_t j = 0; j < nc; ++j) {
      if (j) text += "  ";
      const std::string pad(width[j] - text_width(line[j]), ' ');
      text += left[j] ? line[j] + pad : pad + line[j];
    }
    while (!text.empty() && text.back() == ' ') text.pop_back();
    os << text << '\n';
  }
  return os.str();
}

std::string Table::to_csv() const {
  std::ostringstream os;
  os << "# units:";
  for (std::size_t j = 0; j < columns_.size(); ++j)
    os << (j ? ", " : " ") << columns_[j].name << " [" << columns_[j].unit << "]";
  os << '\n';
  for (std::size_t j = 0; j < columns_.size(); ++j) os << (j ? "," : "") << csv_escape(columns_[j].name);
  os << '\n';
  for (const auto& r : rows_) {
    for (std::size_t j = 0; j < r.size(); ++j) os << (j ? "," : "") << csv_escape(exact_text(r[j]));
    os << '\n';
  }
  return os.str();
}

std::string Table::to_json() const {
  nlohmann::ordered_json j;
  j["table"] = name_;
  auto& cols = j["columns"] = nlohmann::ordered_json::array();
  for (const auto& c : columns_)
    cols.push_back({{"name", c.name}, {"unit", c.unit}, {"description", c.description}});
  auto& rows = j["rows"] = nlohmann::ordered_json::array();
  for (const auto& r : rows_) {
    nlohmann::ordered_json o = nlohmann::ordered_json::object();
    for (std::size_t k = 0; k < r.size(); ++k) {
      const auto& name = columns_[k].name;
      if (const double* d = std::get_if<double>(&r[k])) {
        if (std::isfinite(*d))
          o[name] = *d;
        else
          o[name] = nullptr;  // JSON has no NaN/inf
      } else if (const auto* i = std::get_if<std::int64_t>(&r[k])) {
        o[name] = *i;
      } else {
        o[name] = std::get<std::string>(r[k]);
      }
    }
    rows.push_back(std::move(o));
  }
  return j.dump(2) + "\n";
}

std::vector<std::vector<std::string>> split_csv(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream is(text);
  std::string line;
  while (std::getline(is, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ls(line);
    std::string cell;
    while (std::getline(ls, cell, ',')) cells.push_back(cell);
    // getline drops an empty last cell ("a,b," is three cells): a row of a scene with
    // replicas ends in empty *_se_* cells for a theory method.
    if (line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

std::string Table::render(Format f) const {
  switch (f) {
    case Format::Table:
      return to_text();
    case Format::Csv:
      return to_csv();
    case Format::Json:
      return to_json();
  }
  return {};
}

}  // namespace granular::compare
