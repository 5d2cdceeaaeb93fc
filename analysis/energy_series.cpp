#include "analysis/energy_series.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

#include "analysis/stats.h"

namespace sp::analysis {

namespace {
std::string errorText(const std::string& source, std::size_t line, std::size_t column, const std::string& what) {
  std::string s = source;
  if (line > 0) s += ", line " + std::to_string(line);
  if (column > 0) s += ", column " + std::to_string(column);
  return s + ": " + what;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> splitFields(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

bool parseDouble(std::string_view s, double& v) {
  if (s.empty()) return false;
  if (s.front() == '+') s.remove_prefix(1);
  const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
  return res.ec == std::errc() && res.ptr == s.data() + s.size();
}
}  // namespace

InputError::InputError(std::string source, std::size_t line, std::size_t column, const std::string& what)
    : std::runtime_error(errorText(source, line, column, what)), source_(std::move(source)), line_(line), column_(column) {}

const std::vector<std::string>& requiredEnergyColumns() {
  static const std::vector<std::string> cols = {
      "time", "potential", "kinetic", "kinetic_pile_x", "kinetic_pile_y", "kinetic_pile_z",
      "kinetic_stream_x", "kinetic_stream_y", "kinetic_stream_z", "rotational_x", "rotational_y",
      "rotational_z", "grains_funnel", "grains_stream", "grains_pile", "max_overlap_ratio"};
  return cols;
}

EnergySeries::EnergySeries(std::vector<std::string> names, std::vector<std::vector<double>> columns)
    : names_(std::move(names)), columns_(std::move(columns)) {
  if (names_.size() != columns_.size()) throw std::invalid_argument("EnergySeries: names and columns differ in count");
  for (const auto& c : columns_)
    if (c.size() != size()) throw std::invalid_argument("EnergySeries: columns differ in length");
}

bool EnergySeries::has(std::string_view name) const {
  return std::find(names_.begin(), names_.end(), name) != names_.end();
}

const std::vector<double>& EnergySeries::column(std::string_view name) const {
  const auto it = std::find(names_.begin(), names_.end(), name);
  if (it == names_.end()) throw std::out_of_range("energy series has no column '" + std::string(name) + "'");
  return columns_[static_cast<std::size_t>(it - names_.begin())];
}

std::vector<double> EnergySeries::componentSum(std::string_view prefix) const {
  const std::string p(prefix);
  const auto& x = column(p + "_x");
  const auto& y = column(p + "_y");
  const auto& z = column(p + "_z");
  std::vector<double> s(x.size());
  for (std::size_t i = 0; i < s.size(); ++i) s[i] = x[i] + y[i] + z[i];
  return s;
}

std::vector<double> EnergySeries::pileKinetic() const { return componentSum("kinetic_pile"); }

std::vector<double> EnergySeries::normalisedPotential() const {
  const auto& p = column("potential");
  if (p.empty()) throw AnalysisError("normalised potential: the series is empty");
  if (p.front() == 0.0 || !std::isfinite(p.front()))
    throw AnalysisError("normalised potential: potential at t = 0 is 0 or not finite, cannot normalise");
  std::vector<double> n(p.size());
  for (std::size_t i = 0; i < p.size(); ++i) n[i] = p[i] / p.front();
  return n;
}

double EnergySeries::sampleInterval() const {
  const auto& t = time();
  if (t.size() < 2) throw AnalysisError("sample interval: fewer than 2 samples");
  std::vector<double> d(t.size() - 1);
  for (std::size_t i = 0; i + 1 < t.size(); ++i) d[i] = t[i + 1] - t[i];
  return median(std::move(d));
}

EnergySeries parseEnergyCsv(std::string_view text, const std::string& source) {
  std::vector<std::string> names;
  std::vector<std::vector<double>> cols;
  std::vector<std::size_t> rowLine;
  std::size_t lineNo = 0, pos = 0;
  bool haveHeader = false;
  while (pos <= text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view line = trim(text.substr(pos, nl - pos));
    pos = nl + 1;
    ++lineNo;
    if (line.empty() || line.front() == '#') {
      if (nl == text.size()) break;
      continue;
    }
    const auto fields = splitFields(line);
    if (!haveHeader) {
      for (std::size_t c = 0; c < fields.size(); ++c) {
        if (fields[c].empty()) throw InputError(source, lineNo, c + 1, "empty column name in header");
        const std::string name(fields[c]);
        if (std::find(names.begin(), names.end(), name) != names.end())
          throw InputError(source, lineNo, c + 1, "duplicate column '" + name + "' in header");
        names.push_back(name);
      }
      for (const auto& req : requiredEnergyColumns())
        if (std::find(names.begin(), names.end(), req) == names.end())
          throw InputError(source, lineNo, 0, "header lacks required column '" + req + "'");
      cols.assign(names.size(), {});
      haveHeader = true;
    } else {
      if (fields.size() != names.size())
        throw InputError(source, lineNo, std::min(fields.size(), names.size()) + 1,
                         "row has " + std::to_string(fields.size()) + " fields, header has " +
                             std::to_string(names.size()));
      for (std::size_t c = 0; c < fields.size(); ++c) {
        double v = 0;
        if (!parseDouble(fields[c], v))
          throw InputError(source, lineNo, c + 1,
                           "'" + std::string(fields[c]) + "' is not a number (column '" + names[c] + "')");
        if (!std::isfinite(v))
          throw InputError(source, lineNo, c + 1, "value is not finite (column '" + names[c] + "')");
        cols[c].push_back(v);
      }
      rowLine.push_back(lineNo);
    }
    if (nl == text.size()) break;
  }
  if (!haveHeader) throw InputError(source, 0, 0, "file is empty (no header line)");
  // time must increase strictly
  const auto tIdx = static_cast<std::size_t>(std::find(names.begin(), names.end(), "time") - names.begin());
  const auto& t = cols[tIdx];
  for (std::size_t i = 1; i < t.size(); ++i)
    if (!(t[i] > t[i - 1]))
      throw InputError(source, rowLine[i], tIdx + 1, "time does not increase (previous row has a later or equal time)");
  return EnergySeries(std::move(names), std::move(cols));
}

}  // namespace sp::analysis
