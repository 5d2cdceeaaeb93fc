#include "plot/plot_spec.h"

#include <cmath>

namespace sp::plot {

const std::vector<std::string>& palette() {
  static const std::vector<std::string> p = {"#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00",
                                             "#56B4E9", "#000000", "#8c564b", "#7f7f7f", "#bcbd22"};
  return p;
}

std::string paletteColor(std::size_t i) { return palette()[i % palette().size()]; }

std::size_t dropUnplottable(Series& s, bool logX, bool logY) {
  std::vector<double> x, y;
  const std::size_t n = std::min(s.x.size(), s.y.size());
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
    if ((logX && s.x[i] <= 0) || (logY && s.y[i] <= 0)) continue;
    x.push_back(s.x[i]);
    y.push_back(s.y[i]);
  }
  const std::size_t dropped = std::max(s.x.size(), s.y.size()) - x.size();
  s.x = std::move(x);
  s.y = std::move(y);
  return dropped;
}

}  // namespace sp::plot
