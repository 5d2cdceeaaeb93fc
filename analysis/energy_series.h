#pragma once
// The energy time series of a run (energy.csv, design.md section 3) as a
// table of named columns. Parsing works on text already in memory; reading
// the file is run_folder's job.
#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace sp::analysis {

// A malformed input table: names the source, the 1-based line and column.
class InputError : public std::runtime_error {
public:
  InputError(std::string source, std::size_t line, std::size_t column, const std::string& what);
  const std::string& source() const { return source_; }
  std::size_t line() const { return line_; }      // 0 when not about a line
  std::size_t column() const { return column_; }  // 0 when not about a column
private:
  std::string source_;
  std::size_t line_, column_;
};

// Columns every energy.csv must have (in this order in the solver's output;
// we parse by header name and ignore unknown columns).
const std::vector<std::string>& requiredEnergyColumns();

class EnergySeries {
public:
  EnergySeries() = default;
  EnergySeries(std::vector<std::string> names, std::vector<std::vector<double>> columns);

  std::size_t size() const { return columns_.empty() ? 0 : columns_.front().size(); }
  const std::vector<std::string>& names() const { return names_; }
  bool has(std::string_view name) const;
  // Throws std::out_of_range naming the missing column.
  const std::vector<double>& column(std::string_view name) const;

  const std::vector<double>& time() const { return column("time"); }
  // kinetic_pile_x + kinetic_pile_y + kinetic_pile_z.
  std::vector<double> pileKinetic() const;
  // Sum of the three components of a family, e.g. "kinetic_stream" or "rotational".
  std::vector<double> componentSum(std::string_view prefix) const;
  // potential / potential at t = 0 (throws AnalysisError when that is 0).
  std::vector<double> normalisedPotential() const;
  // Sampling interval: median of the time differences (s).
  double sampleInterval() const;

private:
  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
};

// Parses CSV text: a header line, then rows of numbers separated by commas.
// Blank lines at the end are ignored; '#' lines are comments. Every required
// column must be present; every row must have as many fields as the header;
// time must increase strictly. Errors throw InputError(source, line, column).
EnergySeries parseEnergyCsv(std::string_view text, const std::string& source = "energy.csv");

}  // namespace sp::analysis
