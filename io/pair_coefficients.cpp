#include "io/pair_coefficients.h"

#include "io/scene_reader.h"

namespace sp::io {

using detail::formatNumber;

std::string rangeRule(const PairCoefficient& c) {
  // Appended piece by piece: "literal" + std::string&& trips GCC 12's -Wrestrict.
  std::string r = c.minIncluded ? ">= " : "> ";
  r += formatNumber(c.min);
  if (std::isfinite(c.max)) {
    r += " and <= ";
    r += formatNumber(c.max);
  }
  if (!c.unit.empty()) {
    r += ' ';
    r += c.unit;
  }
  if (!c.why.empty()) {
    r += " (";
    r += c.why;
    r += ')';
  }
  return r;
}

std::string rangeDoc(const PairCoefficient& c) {
  std::string r = c.minIncluded ? (std::isfinite(c.max) ? "[" : "≥ ") : (std::isfinite(c.max) ? "(" : "> ");
  r += formatNumber(c.min);
  if (std::isfinite(c.max)) {
    r += ", ";
    r += formatNumber(c.max);
    r += ']';
  }
  return r;
}

}  // namespace sp::io
