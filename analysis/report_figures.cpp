#include "analysis/report_figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sp::analysis {

using sp::plot::Annotation;
using sp::plot::LegendPosition;
using sp::plot::PlotSpec;
using sp::plot::Series;
using sp::plot::SeriesStyle;

namespace {
std::string num(double v, int prec = 3) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

void periodLines(const Report& r, PlotSpec& s, double yLabel) {
  for (const auto& p : r.periods) s.verticalLines.push_back({p.period.tStart, "#555555"});
  if (!r.periods.empty()) s.verticalLines.push_back({r.periods.back().period.tEnd, "#555555"});
  s.verticalLinesName = r.periods.empty() ? "" : "period boundaries";
  for (const auto& p : r.periods) s.annotations.push_back({0.5 * (p.period.tStart + p.period.tEnd), yLabel, p.period.label});
}

Series ccdfSeries(const Ccdf& c, const std::string& name, std::size_t colour) {
  Series s;
  s.name = name;
  s.x = c.x;
  s.y = c.p;
  s.style = SeriesStyle::Scatter;
  s.markerSize = 5;
  s.color = sp::plot::paletteColor(colour);
  return s;
}

// P(X >= x) of the fitted power law, scaled to the data's P at x_min.
Series powerLawLine(const PowerLawFit& f, const Ccdf& c, const std::string& name, std::size_t colour) {
  Series s;
  s.name = name;
  s.style = SeriesStyle::DashedLine;
  s.color = sp::plot::paletteColor(colour);
  if (c.x.empty()) return s;
  const double xmax = c.x.back();
  const double frac = static_cast<double>(f.nTail) / static_cast<double>(std::max<std::size_t>(1, f.nUsed));
  for (int k = 0; k <= 40; ++k) {
    const double x = f.xmin * std::pow(xmax / f.xmin, k / 40.0);
    s.x.push_back(x);
    s.y.push_back(frac * std::pow(x / f.xmin, f.beta));
  }
  return s;
}

Series truncatedLine(const TruncatedParetoFit& f, std::size_t nAll, const std::string& name, std::size_t colour) {
  Series s;
  s.name = name;
  s.style = SeriesStyle::Line;
  s.width = 2.5;
  s.color = sp::plot::paletteColor(colour);
  const double frac = static_cast<double>(f.n) / static_cast<double>(std::max<std::size_t>(1, nAll));
  for (int k = 0; k < 60; ++k) {
    const double x = f.emin * std::pow(f.emax / f.emin, k / 60.0);
    s.x.push_back(x);
    s.y.push_back(frac * truncatedParetoCcdf(x, f.b, f.emin, f.emax));
  }
  return s;
}

// The mass-loss events of at least minGrains as vertical lines at their starts.
void markRimEvents(PlotSpec& s, const std::vector<RimEvent>& events, int minGrains) {
  std::size_t marked = 0;
  for (const RimEvent& e : events)
    if (e.grainsLost >= minGrains) {
      s.verticalLines.push_back({e.tStart, "#D55E00"});
      ++marked;
    }
  s.verticalLinesName = "events of >= " + std::to_string(minGrains) + " grains lost (" + std::to_string(marked) + ")";
}

}  // namespace

const std::vector<std::string>& allFigureFiles() {
  static const std::vector<std::string> files = {
      "potential_energy.png",  "pile_kinetic_energy.png", "ccdf_periods.png",    "ccdf_overall.png",
      "collapse.png",          "phase_ek_dek.png",        "phase_dek_d2ek.png",  "spectrum_pile.png",
      "spectrum_stream.png",   "spectrum_rotation.png",   "avalanche_sizes.png", "avalanche_durations.png",
      "pile_profile.png",      "flank_moved.png",         "flank_slope.png",     "plate_mass.png",
      "mass_loss_sizes.png",   "mass_loss_kinetic.png",   "mass_loss_waiting.png"};
  return files;
}

void envelope(const std::vector<double>& t, const std::vector<double>& y, std::size_t maxPoints,
              std::vector<double>& outT, std::vector<double>& outY) {
  outT.clear();
  outY.clear();
  const std::size_t n = std::min(t.size(), y.size());
  if (n <= maxPoints || maxPoints < 4) {
    outT.assign(t.begin(), t.begin() + static_cast<std::ptrdiff_t>(n));
    outY.assign(y.begin(), y.begin() + static_cast<std::ptrdiff_t>(n));
    return;
  }
  const std::size_t bucket = (2 * n + maxPoints - 1) / maxPoints;
  for (std::size_t b = 0; b < n; b += bucket) {
    const std::size_t e = std::min(n, b + bucket);
    std::size_t imin = b, imax = b;
    for (std::size_t i = b; i < e; ++i) {
      if (y[i] < y[imin]) imin = i;
      if (y[i] > y[imax]) imax = i;
    }
    const std::size_t a = std::min(imin, imax), c = std::max(imin, imax);
    outT.push_back(t[a]);
    outY.push_back(y[a]);
    if (c != a) {
      outT.push_back(t[c]);
      outY.push_back(y[c]);
    }
  }
}

std::vector<Figure> reportFigures(const Report& r) {
  std::vector<Figure> figs;
  if (r.energyStatus != "ok") {
    // only the pile profile can be drawn
  } else {
    if (!r.potentialNormalised.empty()) {
      PlotSpec s;
      s.title = "Normalised potential energy of the system";
      s.x.label = "time (s)";
      s.y.label = "E_p / " + r.potentialNormalisedBy + " (1)";
      Series line;
      line.name = "E_p / " + r.potentialNormalisedBy;
      envelope(r.time, r.potentialNormalised, 4000, line.x, line.y);
      s.series.push_back(line);
      const double ymax = *std::max_element(r.potentialNormalised.begin(), r.potentialNormalised.end());
      periodLines(r, s, ymax);
      s.legend = LegendPosition::Bottom;
      figs.push_back({"potential_energy.png", s});
    }
    {
      PlotSpec s;
      s.title = "Kinetic energy of the pile, periods I..N";
      s.x.label = "time (s)";
      s.y.label = "pile kinetic energy E_k (J)";
      Series line;
      line.name = "E_k (pile, x + y + z)";
      line.width = 1.2;
      envelope(r.time, r.pileKinetic, 4000, line.x, line.y);
      if (r.avalancheFlank) line.color = "#999999";
      s.series.push_back(line);
      const std::vector<double>& signal = r.avalancheEnergy.size() == r.time.size() ? r.avalancheEnergy : r.pileKinetic;
      if (r.avalancheFlank) {
        // the avalanche definition reads the flank alone (the landers left out)
        Series flank;
        flank.name = "E_k (flank: outside the impact zone)";
        flank.color = "#0072B2";  // not the threshold's orange
        flank.width = 1.2;
        envelope(r.time, signal, 4000, flank.x, flank.y);
        s.series.push_back(flank);
      }
      if (r.avalanches.ok() && !r.time.empty()) {
        const auto& a = *r.avalanches.value;
        Series th;
        th.name = "avalanche threshold (median + 3 MAD-sigma)";
        th.style = SeriesStyle::DashedLine;
        th.color = "#D55E00";
        th.width = 1.5;
        if (a.thresholdSeries.empty()) {
          th.x = {r.time.front(), r.time.back()};
          th.y = {a.threshold, a.threshold};
        } else {
          th.name = "avalanche threshold (running median + 3 MAD-sigma)";
          const std::vector<double> t(r.time.begin() + static_cast<std::ptrdiff_t>(r.avalancheOffset),
                                      r.time.begin() + static_cast<std::ptrdiff_t>(r.avalancheOffset + a.thresholdSeries.size()));
          envelope(t, a.thresholdSeries, 2000, th.x, th.y);
        }
        s.series.push_back(th);
        Series ev;
        ev.name = "avalanche peaks";
        ev.style = SeriesStyle::Scatter;
        ev.color = "#CC79A7";
        ev.markerSize = 7;
        for (const auto& e : a.events) {
          std::size_t ip = r.avalancheOffset + e.begin;
          for (std::size_t i = r.avalancheOffset + e.begin; i < r.avalancheOffset + e.end; ++i)
            if (signal[i] > signal[ip]) ip = i;
          ev.x.push_back(r.time[ip]);
          ev.y.push_back(signal[ip]);
        }
        if (!ev.x.empty()) s.series.push_back(ev);
      }
      const double ymax = r.pileKinetic.empty() ? 1 : *std::max_element(r.pileKinetic.begin(), r.pileKinetic.end());
      periodLines(r, s, ymax);
      s.legend = LegendPosition::Bottom;
      figs.push_back({"pile_kinetic_energy.png", s});
    }
    // cumulative distributions per period with fits
    {
      PlotSpec s;
      s.title = "Cumulative frequency-magnitude distribution of E_k per period";
      s.x.label = "pile kinetic energy E_k (J)";
      s.y.label = "P(E_k >= x) (1)";
      s.x.log = s.y.log = true;
      bool any = false;
      for (std::size_t i = 0; i < r.periods.size(); ++i) {
        const auto& p = r.periods[i];
        if (p.ccdf.x.empty()) continue;
        any = true;
        s.series.push_back(ccdfSeries(p.ccdf, p.period.label + " data", i));
        if (p.powerLaw.ok())
          s.series.push_back(powerLawLine(*p.powerLaw.value, p.ccdf,
                                          p.period.label + " power law β=" + num(p.powerLaw.value->beta, 2), i));
        if (p.truncatedPareto.ok())
          s.series.push_back(truncatedLine(*p.truncatedPareto.value, p.ek.size() - p.truncatedPareto.value->nDropped,
                                           p.period.label + " truncated Pareto β=" + num(p.truncatedPareto.value->b, 2), i));
      }
      if (any) figs.push_back({"ccdf_periods.png", s});
    }
    if (!r.overallCcdf.x.empty()) {
      PlotSpec s;
      s.title = "Cumulative distribution of E_k over the pour";
      s.x.label = "pile kinetic energy E_k (J)";
      s.y.label = "P(E_k >= x) (1)";
      s.x.log = s.y.log = true;
      s.series.push_back(ccdfSeries(r.overallCcdf, "data", 0));
      if (r.overall.ok())
        s.series.push_back(powerLawLine(*r.overall.value, r.overallCcdf,
                                        "power law β=" + num(r.overall.value->beta, 3) + ", x_min=" + num(r.overall.value->xmin, 2) + " J", 1));
      // the paper's slope, drawn through the same anchor
      if (r.overall.ok()) {
        PowerLawFit paper = *r.overall.value;
        paper.beta = PaperValues::betaOverall;
        Series ps = powerLawLine(paper, r.overallCcdf, "paper β=-0.78 (same anchor)", 6);
        ps.width = 1.2;
        s.series.push_back(ps);
      }
      s.legend = LegendPosition::Bottom;
      figs.push_back({"ccdf_overall.png", s});
    }
    if (r.collapse.ok()) {
      PlotSpec s;
      const double D = r.collapse.value->D;
      s.title = "Finite-size scaling collapse, D = " + num(D, 3);
      s.x.label = "E_k / E_p^D (J^(1-D))";
      s.y.label = "P(E_k >= x) (1)";
      s.x.log = s.y.log = true;
      for (std::size_t i = 0; i < r.periods.size(); ++i) {
        const auto& p = r.periods[i];
        if (p.ccdf.x.empty() || !(p.ep > 0)) continue;
        Ccdf c = p.ccdf;
        const double scale = std::pow(p.ep, D);
        for (double& x : c.x) x /= scale;
        s.series.push_back(ccdfSeries(c, p.period.label + " (E_p = " + num(p.ep, 3) + " J)", i));
      }
      figs.push_back({"collapse.png", s});
    }
    {
      PlotSpec a, b;
      a.title = "Phase plot: E_k against δE_k";
      a.x.label = "pile kinetic energy E_k (J)";
      a.y.label = "δE_k per sample (J)";
      b.title = "Phase plot: δE_k against δ²E_k";
      b.x.label = "δE_k per sample (J)";
      b.y.label = "δ²E_k per sample² (J)";
      bool any = false;
      for (std::size_t i = 0; i < r.periods.size(); ++i) {
        const auto& p = r.periods[i];
        if (!p.phase.ok()) continue;
        any = true;
        const std::vector<double> ek(r.pileKinetic.begin() + static_cast<std::ptrdiff_t>(p.period.begin),
                                     r.pileKinetic.begin() + static_cast<std::ptrdiff_t>(p.period.end));
        const std::size_t st = std::max<std::size_t>(1, ek.size() / 3000);
        const PhaseData d = phaseData(ek, st);
        Series sa, sb;
        sa.name = sb.name = p.period.label;
        sa.style = sb.style = SeriesStyle::Scatter;
        sa.markerSize = sb.markerSize = 4;
        sa.color = sb.color = sp::plot::paletteColor(i);
        sa.x = d.ek;
        sa.y = d.dEk;
        sb.x = d.dEk2;
        sb.y = d.d2Ek;
        a.series.push_back(sa);
        b.series.push_back(sb);
      }
      if (any) {
        figs.push_back({"phase_ek_dek.png", a});
        figs.push_back({"phase_dek_d2ek.png", b});
      }
    }
    for (const std::string group : {"pile", "stream", "rotation"}) {
      PlotSpec s;
      const std::string what = group == "pile" ? "kinetic energy of the pile"
                               : group == "stream" ? "kinetic energy of the stream"
                                                   : "rotational kinetic energy";
      s.title = "Power spectrum, " + what;
      s.x.label = "frequency f (Hz)";
      s.y.label = "PSD (J²/Hz)";
      s.x.log = s.y.log = true;
      std::size_t k = 0;
      std::string paperColour;
      for (const auto& sr : r.spectra) {
        if (sr.group != group) continue;
        // the paper's reading: "white", or per axis when they differ ("x, y brown; z white")
        const std::string axisLetter = sr.name.substr(sr.name.size() - 1);
        if (paperColour.empty()) paperColour = axisLetter + " " + sr.paperColour;
        else if (paperColour.size() > sr.paperColour.size() &&
                 paperColour.compare(paperColour.size() - sr.paperColour.size(), sr.paperColour.size(), sr.paperColour) == 0)
          paperColour.insert(paperColour.size() - sr.paperColour.size() - 1, ", " + axisLetter);
        else paperColour += "; " + axisLetter + " " + sr.paperColour;
        if (!sr.spectrum.ok()) continue;
        const auto& sp = *sr.spectrum.value;
        const std::string axisName = sr.name.substr(sr.name.size() - 1);
        Series line;
        line.name = axisName;
        line.width = 1.2;
        line.color = sp::plot::paletteColor(k);
        line.x.assign(sp.f.begin() + 1, sp.f.end());
        line.y.assign(sp.psd.begin() + 1, sp.psd.end());
        if (sr.slope.ok()) {
          const auto& f = *sr.slope.value;
          line.name += ": slope " + num(f.slope, 2) + " (" + f.colour + ")";
          s.series.push_back(line);
          Series fit;
          fit.name = "";
          fit.inLegend = false;
          fit.style = SeriesStyle::DashedLine;
          fit.width = 2.5;
          fit.color = "#000000";
          // line through the binned points: log10 P = a + slope log10 f
          double a = 0;
          for (std::size_t i = 0; i < f.binF.size(); ++i) a += std::log10(f.binPsd[i]) - f.slope * std::log10(f.binF[i]);
          a /= static_cast<double>(std::max<std::size_t>(1, f.binF.size()));
          fit.x = {f.fLow, f.fHigh};
          fit.y = {std::pow(10.0, a + f.slope * std::log10(f.fLow)), std::pow(10.0, a + f.slope * std::log10(f.fHigh))};
          s.series.push_back(fit);
        } else {
          s.series.push_back(line);
        }
        ++k;
      }
      if (k > 0) {
        // all three the same: "paper: white"
        const std::string c = r.spectra.empty() ? "" : paperColour.substr(paperColour.rfind(' ') + 1);
        if (paperColour.find(';') == std::string::npos) paperColour = c;
        if (!paperColour.empty()) s.title += " (paper: " + paperColour + ")";
        s.legend = LegendPosition::Bottom;
        s.series.push_back({"fitted slope over the band", {}, {}, SeriesStyle::DashedLine, "#000000", 2.5, 6, true});
        figs.push_back({"spectrum_" + group + ".png", s});
      }
    }
    if (r.avalanches.ok() && !r.avalanches.value->events.empty()) {
      std::vector<double> sizes, durations;
      for (const auto& e : r.avalanches.value->events) {
        sizes.push_back(e.release);
        durations.push_back(e.duration);
      }
      const auto mk = [&](const std::vector<double>& v, const Outcome<PowerLawFit>& fit, const std::string& title,
                          const std::string& xl, const std::string& file, const std::string& unit) {
        PlotSpec s;
        s.title = title + " (" + std::to_string(v.size()) + " avalanches)";
        s.x.label = xl;
        s.y.label = "P(X >= x) (1)";
        s.x.log = s.y.log = true;
        const Ccdf c = empiricalCcdf(v, 400);
        s.series.push_back(ccdfSeries(c, "avalanches", 0));
        if (fit.ok())
          s.series.push_back(powerLawLine(*fit.value, c,
                                          "power law β=" + num(fit.value->beta, 2) + " above " + num(fit.value->xmin, 2) + " " + unit, 1));
        s.legend = LegendPosition::Bottom;
        figs.push_back({file, s});
      };
      mk(sizes, r.avalancheSizeFit, "Avalanche sizes: kinetic energy released", "released energy (J)", "avalanche_sizes.png", "J");
      mk(durations, r.avalancheDurationFit, "Avalanche durations", "duration (s)", "avalanche_durations.png", "s");
    }
  }
  if (r.rimEvents.ok() && !r.pileMass.empty() && r.pileMass.size() == r.time.size()) {
    // Held's signal: the mass on the plate against time, the mass-loss
    // events of at least rimFitMinGrains marked
    const RimEventResult& rim = *r.rimEvents.value;
    PlotSpec s;
    s.title = "Mass on the plate (pile grains above z = 0), mass-loss events marked";
    s.x.label = "time (s)";
    s.y.label = "pile mass (kg)";
    Series line{"pile_mass", {}, {}, SeriesStyle::Line, "#0072B2", 1.5, 6, true};
    envelope(r.time, r.pileMass, 4000, line.x, line.y);
    s.series.push_back(line);
    markRimEvents(s, rim.events, r.rimFitMinGrains);
    s.legend = LegendPosition::Bottom;
    figs.push_back({"plate_mass.png", s});
    std::vector<double> sizes;
    for (const RimEvent& e : rim.events)
      if (e.grainsLost >= r.rimFitMinGrains) sizes.push_back(e.grainsLost);
    if (!sizes.empty()) {
      PlotSpec c;
      c.title = "Mass-loss event sizes (" + std::to_string(sizes.size()) + " events of >= " +
                std::to_string(r.rimFitMinGrains) + " grains)";
      c.x.label = "grains lost over the rim (1)";
      c.y.label = "P(X >= x) (1)";
      c.x.log = c.y.log = true;
      const Ccdf cc = empiricalCcdf(sizes, 400);
      c.series.push_back(ccdfSeries(cc, "events", 0));
      if (r.rimFits.size.ok())
        c.series.push_back(powerLawLine(*r.rimFits.size.value, cc,
                                        "power law β=" + num(r.rimFits.size.value->beta, 2) + " above " +
                                            num(r.rimFits.size.value->xmin, 2) + " grains",
                                        1));
      c.legend = LegendPosition::Bottom;
      figs.push_back({"mass_loss_sizes.png", c});
    }
    if (r.avalancheEnergy.size() == r.time.size() && !r.time.empty()) {
      // the slides seen as motion: the avalanche signal with the large events marked
      PlotSpec k;
      k.title = "The avalanche signal's kinetic energy, mass-loss events of >= " + std::to_string(r.rimSlopeMinGrains) +
                " grains marked";
      k.x.label = "time (s)";
      k.y.label = "kinetic energy (J)";
      Series kinetic{r.avalancheSignalName, {}, {}, SeriesStyle::Line, "#0072B2", 1.0, 6, true};
      envelope(r.time, r.avalancheEnergy, 4000, kinetic.x, kinetic.y);
      k.series.push_back(kinetic);
      markRimEvents(k, rim.events, r.rimSlopeMinGrains);
      k.y.min = 0;
      k.legend = LegendPosition::Bottom;
      figs.push_back({"mass_loss_kinetic.png", k});
    }
    std::vector<double> waits;
    for (const RimEvent& e : eventsOfAtLeast(rim.events, 5, rim.options.fromS))
      if (e.waitingS > 0) waits.push_back(e.waitingS);
    if (waits.size() >= 5) {
      // against a Poisson process of the same rate (a straight line here):
      // clustered events bend above it at short waits, periodic ones below
      PlotSpec w;
      w.title = "Waiting times between mass-loss events of >= 5 grains (" + std::to_string(waits.size()) + ")";
      w.x.label = "waiting time (s)";
      w.y.label = "P(T >= t) (1)";
      w.y.log = true;
      const Ccdf cc = empiricalCcdf(waits, 400);
      w.series.push_back(ccdfSeries(cc, "events", 0));
      double meanWait = 0, longest = 0;
      for (double v : waits) {
        meanWait += v / double(waits.size());
        longest = std::max(longest, v);
      }
      Series poisson{"Poisson process, mean " + num(meanWait, 3) + " s", {}, {}, SeriesStyle::DashedLine, "#555555", 1.5, 6, true};
      for (int i = 0; i <= 60; ++i) {
        const double t = longest * i / 60.0;
        poisson.x.push_back(t);
        poisson.y.push_back(std::exp(-t / meanWait));
      }
      w.series.push_back(poisson);
      w.legend = LegendPosition::Bottom;
      figs.push_back({"mass_loss_waiting.png", w});
    }
  }
  if (r.flank.ok()) {
    // the flank check: grains moved down the flank per frame interval and the
    // slope per frame, with the energy avalanches as vertical lines
    const FlankCheck& f = *r.flank.value;
    std::vector<sp::plot::VerticalLine> energy;
    for (const auto& e : f.energyEvents) energy.push_back({0.5 * (e.tStart + e.tEnd), "#CC79A7"});
    const std::string energyName = energy.empty() ? "" : "energy avalanches (" + std::to_string(energy.size()) + ")";
    {
      PlotSpec s;
      s.title = "Flank check: pile grains moved down the flank by more than one grain spacing per frame interval";
      s.x.label = "time (s), middle of the frame interval";
      s.y.label = "grains moved down (1)";
      Series moved{"moved down", {}, {}, SeriesStyle::Line, "#0072B2", 2.0, 6, true};
      Series thr{"flank-event threshold (running median + 3 sigma)", {}, {}, SeriesStyle::DashedLine, "#555555", 1.5, 6, true};
      Series ev{"flank events", {}, {}, SeriesStyle::Scatter, "#D55E00", 2.0, 9, true};
      for (const auto& iv : f.intervals) {
        if (!iv.measured) continue;
        const double tm = 0.5 * (iv.t0 + iv.t1);
        moved.x.push_back(tm);
        moved.y.push_back(static_cast<double>(iv.movedDown));
        if (std::isfinite(iv.movedThreshold)) {
          thr.x.push_back(tm);
          thr.y.push_back(iv.movedThreshold);
        }
        if (iv.event()) {
          ev.x.push_back(tm);
          ev.y.push_back(static_cast<double>(iv.movedDown));
        }
      }
      s.series = {moved, thr};
      if (!ev.x.empty()) s.series.push_back(ev);
      s.verticalLines = energy;
      s.verticalLinesName = energyName;
      s.y.min = 0;
      s.legend = LegendPosition::Bottom;
      figs.push_back({"flank_moved.png", s});
    }
    {
      PlotSpec s;
      s.title = "Flank check: slope of the pile per frame (angle-of-repose fit)";
      s.x.label = "time (s)";
      s.y.label = "slope angle (°)";
      Series ang{"slope", {}, {}, SeriesStyle::Line, "#0072B2", 2.0, 6, true};
      Series drops{"slope drops (flank events)", {}, {}, SeriesStyle::Scatter, "#D55E00", 2.0, 9, true};
      for (std::size_t k = 0; k < f.frames.size(); ++k) {
        if (!f.frames[k].angleOk) continue;
        ang.x.push_back(f.frames[k].time);
        ang.y.push_back(f.frames[k].angleDeg);
        if (k > 0 && f.intervals[k - 1].slopeDrop) {
          drops.x.push_back(f.frames[k].time);
          drops.y.push_back(f.frames[k].angleDeg);
        }
      }
      if (ang.x.size() >= 2) {
        Series paper{"34° (the paper)", {ang.x.front(), ang.x.back()},
                     {PaperValues::angleOfReposeDeg, PaperValues::angleOfReposeDeg}, SeriesStyle::DashedLine, "#555555", 1.5, 6, true};
        s.series = {ang, paper};
        if (!drops.x.empty()) s.series.push_back(drops);
        s.verticalLines = energy;
        s.verticalLinesName = energyName;
        s.legend = LegendPosition::Bottom;
        figs.push_back({"flank_slope.png", s});
      }
    }
  }
  if (r.angle.ok()) {
    const auto& a = *r.angle.value;
    PlotSpec s;
    char angle[64];
    std::snprintf(angle, sizeof angle, "%.1f° ± %.1f°", a.angleDeg, a.stdErrDeg);
    s.title = std::string("Final pile surface profile, angle of repose ") + angle + " (paper ≈ 34°)";
    s.x.label = "distance from the pile axis r (mm)";
    s.y.label = "height z (mm)";
    Series prof;
    prof.name = "surface (highest grain centre per cell, mean per radial bin)";
    prof.style = SeriesStyle::Scatter;
    prof.markerSize = 8;
    for (std::size_t i = 0; i < a.profileR.size(); ++i) {
      prof.x.push_back(a.profileR[i] * 1e3);
      prof.y.push_back(a.profileZ[i] * 1e3);
    }
    s.series.push_back(prof);
    Series fit;
    fit.name = "fit z = h - tan(θ) r over the flank";
    fit.color = "#D55E00";
    fit.width = 2.5;
    fit.x = {a.fitRMin * 1e3, a.fitRMax * 1e3};
    fit.y = {(a.intercept + a.slope * a.fitRMin) * 1e3, (a.intercept + a.slope * a.fitRMax) * 1e3};
    s.series.push_back(fit);
    Series paper;
    paper.name = "34° through the same mid-flank point";
    paper.style = SeriesStyle::DashedLine;
    paper.color = "#555555";
    const double rm = 0.5 * (a.fitRMin + a.fitRMax), zm = a.intercept + a.slope * rm;
    const double t = std::tan(PaperValues::angleOfReposeDeg * 3.14159265358979 / 180.0);
    paper.x = {a.fitRMin * 1e3, a.fitRMax * 1e3};
    paper.y = {(zm + t * (rm - a.fitRMin)) * 1e3, (zm - t * (a.fitRMax - rm)) * 1e3};
    s.series.push_back(paper);
    s.x.min = 0;
    s.y.min = 0;
    s.legend = LegendPosition::Bottom;
    figs.push_back({"pile_profile.png", s});
  }
  return figs;
}

}  // namespace sp::analysis
