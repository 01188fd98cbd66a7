#include "server/store/sql_database.h"

#include <cmath>
#include <cstdlib>
#include <limits>

namespace rlc::store_detail {

std::string SqlParams::Add(SqlValue value) {
  values_.push_back(std::move(value));
  return "$" + std::to_string(values_.size());
}

std::string SqlParams::Text(std::string_view value) { return Add(std::string(value)); }
std::string SqlParams::TextOrNull(std::string_view value) { return value.empty() ? Null() : Text(value); }
std::string SqlParams::Real(double value) { return std::isnan(value) ? Null() : Add(value); }
std::string SqlParams::OptionalReal(std::optional<double> value) { return value ? Real(*value) : Null(); }
std::string SqlParams::Integer(std::int64_t value) { return Add(value); }
std::string SqlParams::Null() { return Add(std::monostate{}); }

const SqlValue& SqlResult::At(int row, int column) const {
  return rows_.at(static_cast<std::size_t>(row)).at(static_cast<std::size_t>(column));
}

bool SqlResult::IsNull(int row, int column) const { return std::holds_alternative<std::monostate>(At(row, column)); }

std::string SqlResult::Text(int row, int column) const {
  const SqlValue& v = At(row, column);
  if (const auto* text = std::get_if<std::string>(&v)) return *text;
  if (const auto* integer = std::get_if<std::int64_t>(&v)) return std::to_string(*integer);
  if (const auto* real = std::get_if<double>(&v)) return std::to_string(*real);
  return "";
}

double SqlResult::Real(int row, int column) const {
  const SqlValue& v = At(row, column);
  if (const auto* real = std::get_if<double>(&v)) return *real;
  if (const auto* integer = std::get_if<std::int64_t>(&v)) return static_cast<double>(*integer);
  if (const auto* text = std::get_if<std::string>(&v)) return std::strtod(text->c_str(), nullptr);  // exact
  return std::numeric_limits<double>::quiet_NaN();
}

std::optional<double> SqlResult::OptionalReal(int row, int column) const {
  if (IsNull(row, column)) return std::nullopt;
  return Real(row, column);
}

std::int64_t SqlResult::Integer(int row, int column) const {
  const SqlValue& v = At(row, column);
  if (const auto* integer = std::get_if<std::int64_t>(&v)) return *integer;
  if (const auto* real = std::get_if<double>(&v)) return static_cast<std::int64_t>(*real);
  if (const auto* text = std::get_if<std::string>(&v)) return std::strtoll(text->c_str(), nullptr, 10);
  return 0;
}

bool SqlResult::Bool(int row, int column) const {
  const SqlValue& v = At(row, column);
  if (const auto* text = std::get_if<std::string>(&v)) return *text == "t" || *text == "true" || *text == "1";
  return Integer(row, column) != 0;  // SQLite's 0/1
}

}  // namespace rlc::store_detail
