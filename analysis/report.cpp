#include "analysis/number_format.h"
#include "analysis/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>

namespace sp::analysis {

namespace {
template <class T, class F>
Outcome<T> attempt(F&& f) {
  Outcome<T> o;
  try {
    o.value = f();
  } catch (const std::exception& e) {
    o.error = e.what();
  }
  return o;
}

std::vector<double> slice(const std::vector<double>& v, std::size_t b, std::size_t e) {
  return std::vector<double>(v.begin() + static_cast<std::ptrdiff_t>(b), v.begin() + static_cast<std::ptrdiff_t>(e));
}

std::vector<double> decimate(const std::vector<double>& v, std::size_t maxN) {
  if (maxN == 0 || v.size() <= maxN) return v;
  const std::size_t stride = (v.size() + maxN - 1) / maxN;
  std::vector<double> out;
  for (std::size_t i = 0; i < v.size(); i += stride) out.push_back(v[i]);
  return out;
}

std::size_t blockFor(const std::vector<double>& x) {
  return std::clamp<std::size_t>(correlationLength(x), 1, std::max<std::size_t>(1, x.size() / 20));
}

std::string num(double v, int prec = 3) { return formatNumber(v, prec); }
std::string ci(const Interval& i, int prec = 3) { return formatInterval(i, prec); }

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  return buf;
}

bool inside(double v, const Interval& i) { return v >= i.lo && v <= i.hi; }

struct SpectrumDef {
  const char *name, *column, *group, *paper;
};
const SpectrumDef kSpectra[] = {{"pile_x", "kinetic_pile_x", "pile", "brown"},
                          {"pile_y", "kinetic_pile_y", "pile", "brown"},
                          {"pile_z", "kinetic_pile_z", "pile", "white"},
                          {"stream_x", "kinetic_stream_x", "stream", "white"},
                          {"stream_y", "kinetic_stream_y", "stream", "white"},
                          {"stream_z", "kinetic_stream_z", "stream", "white"},
                          {"rotation_x", "rotational_x", "rotation", "pink"},
                          {"rotation_y", "rotational_y", "rotation", "pink"},
                          {"rotation_z", "rotational_z", "rotation", "pink"}};

SpectrumResult spectrumEntry(const SpectrumDef& d) {
  SpectrumResult sr;
  sr.name = d.name;
  sr.column = d.column;
  sr.group = d.group;
  sr.paperColour = d.paper;
  return sr;
}
void addComparison(Report& r) {
  auto row = [&](std::string q, std::string paper, std::string ours, std::string verdict, std::string noteText) {
    r.comparison.push_back({std::move(q), std::move(paper), std::move(ours), std::move(verdict), std::move(noteText)});
  };
  if (r.angle.ok()) {
    const auto& a = *r.angle.value;
    const double tol = 2.0 + 2.0 * a.stdErrDeg;
    const bool ok = std::abs(a.angleDeg - PaperValues::angleOfReposeDeg) <= tol;
    row("angle of repose (deg)", "≈ 34", fixed(a.angleDeg, 1) + " ± " + fixed(a.stdErrDeg, 1) + " (sector SD " + fixed(a.sectorSpreadDeg, 1) + ")",
        ok ? "agrees" : "differs", "agreement: within 2° + 2 SE of 34°");
  } else {
    row("angle of repose (deg)", "≈ 34", "n/a", "not available", r.angle.error);
  }
  if (r.overall.ok()) {
    const auto& f = *r.overall.value;
    const bool ok = inside(PaperValues::betaOverall, f.betaCI);
    row("β, cumulative power law over the pour", "-0.78", num(f.beta) + " " + ci(f.betaCI), ok ? "agrees" : "differs",
        "P(E_k ≥ x) ∝ x^β above x_min = " + num(f.xmin) + " J; agreement: paper value inside our 95 % CI");
  } else {
    row("β, cumulative power law over the pour", "-0.78", "n/a", "not available", r.overall.error);
  }
  for (std::size_t i = 0; i < 4; ++i) {
    const std::string label = "β, truncated Pareto, period " + romanNumeral(static_cast<int>(i) + 1);
    const std::string paper = num(PaperValues::betaPeriods[i]);
    if (i < r.periods.size() && r.periods[i].truncatedPareto.ok()) {
      const auto& f = *r.periods[i].truncatedPareto.value;
      const bool ok = inside(PaperValues::betaPeriods[i], f.bCI);
      row(label, paper, num(f.b) + " " + ci(f.bCI), ok ? "agrees" : "differs",
          "eq. 12, E_min = " + num(f.emin) + " J, E_max = " + num(f.emax) + " J");
    } else {
      row(label, paper, "n/a", "not available", i < r.periods.size() ? r.periods[i].truncatedPareto.error : "fewer than 4 periods");
    }
  }
  if (r.collapse.ok()) {
    const auto& c = *r.collapse.value;
    const bool ok = inside(PaperValues::D, c.dCI);
    row("D, finite-size scaling", "0.56", num(c.D) + " " + ci(c.dCI), ok ? "agrees" : "differs",
        "spread at our D " + num(c.spreadAtD) + ", at 0.56 " + num(r.spreadAtPaperD) + ", at 0 " + num(c.spreadAtZero));
  } else {
    row("D, finite-size scaling", "0.56", "n/a", "not available", r.collapse.error);
  }
  if (r.potentialLine.ok()) {
    const auto& f = *r.potentialLine.value;
    const bool ok = f.r2 >= 0.99;
    row("E_p over the pour", "a straight line (constant throughput); it falls: the funnel was filled at t = 0",
        std::string(f.slope < 0 ? "falls" : "rises") + " at " + num(f.slope) + " J/s, R² = " + fixed(f.r2, 4),
        ok ? "agrees" : "differs",
        "agreement: R² ≥ 0.99 of a line over the pour (a continuous fill inserts the grains over the pour, so its E_p "
        "rises: the linearity is the paper's point, the sign follows the fill)");
  } else {
    row("E_p over the pour", "a straight line (constant throughput)", "n/a", "not available", r.potentialLine.error);
  }
  if (r.avalanches.ok()) {
    const std::size_t n = r.avalanches.value->events.size();
    // The largest run above the k-sigma threshold, in sigmas; none at all
    // is said as such (it read "largest run 0.0 σ").
    const double peak = r.avalanches.value->maxPeakSigmas;
    std::string largest = peak > 0 ? "largest run " + fixed(peak, 1) + " σ"
                                   : "no run above " + fixed(r.avalancheDefinition.k, 1) + " σ";
    if (peak > 0 && r.avalancheDefinition.minReleaseJ() > 0)  // the floor decides where the baseline is silent
      largest += ", releasing at most " + num(r.avalanches.value->maxRelease) + " J of the " +
                 num(r.avalancheDefinition.minReleaseJ()) + " J an event needs";
    row("avalanches during the pour (Fig. 3)", "\"for example five events of large energy dissipation\"",
        std::to_string(n) + " (" + largest + ")", n >= 5 ? "agrees" : "differs",
        "agreement: at least 5 events by the avalanche definition (docs/analysis-report.md)");
  } else {
    row("avalanches during the pour (Fig. 3)", "five events", "n/a", "not available", r.avalanches.error);
  }
  for (const auto& sr : r.spectra) {
    const std::string q = "spectrum colour, " + sr.name;
    if (sr.slope.ok()) {
      const auto& f = *sr.slope.value;
      row(q, sr.paperColour, f.colour + " (slope " + num(f.slope) + " ± " + num(f.stdErr, 2) + ")",
          f.colour == sr.paperColour ? "agrees" : "differs",
          "band " + num(f.fLow) + "–" + num(f.fHigh) + " Hz");
    } else {
      row(q, sr.paperColour, "n/a", "not available", sr.slope.error);
    }
  }
}
}  // namespace

std::string Report::status() const {
  if (energyStatus != "ok") return "failed";
  bool all = pour.ok() && periodsError.empty() && overall.ok() && collapse.ok() && avalanches.ok() && angle.ok();
  for (const auto& p : periods) all = all && p.powerLaw.ok() && p.truncatedPareto.ok() && p.phase.ok();
  for (const auto& s : spectra) all = all && s.slope.ok();
  return all ? "ok" : "partial";
}

namespace {

// Per event: the quiet time before it, the potential energy it released, and
// on a bounded plate what it pushed over the rim.
std::vector<EventEffects> eventEffects(const EnergySeries& s, Report& r, const AvalancheResult& a, double pourStartS,
                                       double rimFallS) {
  const std::vector<double>& t = r.time;
  const std::vector<double>& ep = s.column("potential");
  r.avalancheRimColumns = s.has("removed_grains") && s.has("pile_mass");
  r.rimFallS = rimFallS;
  std::vector<EventEffects> out;
  double previousEnd = pourStartS;
  for (const Avalanche& e : a.events) {
    EventEffects x;
    x.waitingS = e.tStart - previousEnd;
    previousEnd = e.tEnd;
    const auto first = std::size_t(std::lower_bound(t.begin(), t.end(), e.tStart) - t.begin());
    const auto last = std::size_t(std::upper_bound(t.begin(), t.end(), e.tEnd) - t.begin());
    const auto lastFall = std::size_t(std::upper_bound(t.begin(), t.end(), e.tEnd + rimFallS) - t.begin());
    if (first < last && last <= ep.size())
      x.potentialDropJ = ep[first] - *std::min_element(ep.begin() + std::ptrdiff_t(first), ep.begin() + std::ptrdiff_t(last));
    if (r.avalancheRimColumns && first < lastFall) {
      const std::vector<double>& removed = s.column("removed_grains");
      const std::vector<double>& mass = s.column("pile_mass");
      x.grainsLost = removed[lastFall - 1] - removed[first];
      x.pileMassDropKg =
          mass[first] - *std::min_element(mass.begin() + std::ptrdiff_t(first), mass.begin() + std::ptrdiff_t(lastFall));
    }
    out.push_back(x);
  }
  return out;
}

// Held's signal on a bounded plate: the grains lost over the rim, in events.
void rimEventsOf(const EnergySeries& s, Report& r, const ReportOptions& opt) {
  const auto note = [&](const std::string& what, const std::string& err) {
    if (!err.empty()) r.messages.push_back(what + ": " + err);
  };
  if (!s.has("removed_grains")) return;
  const std::vector<double>& removed = s.column("removed_grains");
  if (removed.empty() || removed.back() <= removed.front()) return;  // nothing fell: no plate, or a pile inside it
  if (s.has("pile_mass")) r.pileMass = s.column("pile_mass");
  r.rimEvents = attempt<RimEventResult>([&] {
    return detectRimEvents(r.time, removed, s.has("potential_pile") ? std::span<const double>(s.column("potential_pile"))
                                                                     : std::span<const double>(), opt.rimEvents);
  });
  note("mass-loss events", r.rimEvents.error);
  if (!r.rimEvents.ok()) return;
  const std::vector<RimEvent>& all = r.rimEvents.value->events;
  const double from = std::max(opt.rimEvents.fromS, r.time.front());
  r.rimCountsByThreshold = countsByThreshold(all);
  for (double gap : {0.5 * opt.rimEvents.gapS, opt.rimEvents.gapS, 2 * opt.rimEvents.gapS}) {
    RimEventOptions g = opt.rimEvents;
    g.gapS = gap;
    g.minGrains = 1;
    try {
      const std::vector<RimEvent> e = detectRimEvents(r.time, removed, {}, g).events;
      r.rimCountsByGap.push_back({gap, e.size(), eventsOfAtLeast(e, 5, from).size(), eventsOfAtLeast(e, 10, from).size()});
    } catch (const std::exception&) {  // (the same series as above: cannot fail here)
    }
  }
  r.rimFits = fitMassLoss(eventsOfAtLeast(all, r.rimFitMinGrains, from), opt.bootstrap, opt.seed + 4000);
  note("mass-loss sizes, power law", r.rimFits.size.error);
}

}  // namespace

Report buildReport(const EnergySeries* series, const std::string& energyError, const GrainPositions* grains,
                   const std::string& grainsMessage, const ReportOptions& opt) {
  Report r;
  auto note = [&](const std::string& what, const std::string& err) {
    if (!err.empty()) r.messages.push_back(what + ": " + err);
  };

  // ---- angle of repose: independent of the energy series
  if (grains) {
    r.grainsStatus = "ok";
    r.grains = grains->x.size();
    r.angle = attempt<AngleOfRepose>([&] { return fitAngleOfRepose(*grains); });
  } else {
    r.grainsStatus = "missing";
    r.grainsMessage = grainsMessage;
    r.angle.error = "skipped: " + (grainsMessage.empty() ? std::string("no final grain positions") : grainsMessage);
  }
  note("angle of repose", r.angle.error);

  if (!series) {
    r.energyStatus = "error";
    r.energyMessage = energyError.empty() ? "no energy series" : energyError;
    r.messages.insert(r.messages.begin(), "energy.csv: " + r.energyMessage + " (energy analyses skipped)");
    const std::string skip = "skipped: no energy series";
    r.pour.error = r.overall.error = r.collapse.error = r.avalanches.error = skip;
    r.periodsError = skip;
    for (const auto& d : kSpectra) {
      SpectrumResult sr = spectrumEntry(d);
      sr.spectrum.error = sr.slope.error = skip;
      r.spectra.push_back(std::move(sr));
    }
    r.avalancheSizeFit.error = r.avalancheDurationFit.error = skip;
    addComparison(r);
    return r;
  }
  const EnergySeries& s = *series;
  r.energyStatus = "ok";
  r.energyColumns = s.names();
  r.samples = s.size();
  r.time = s.time();
  if (!r.time.empty()) {
    r.tStart = r.time.front();
    r.tEnd = r.time.back();
  }
  try {
    r.dt = s.sampleInterval();
  } catch (const std::exception& e) {
    note("sampling interval", e.what());
  }
  r.pileKinetic = s.pileKinetic();
  {
    const bool flank = s.has("kinetic_flank");
    AvalancheSignal sig = avalancheSignal(flank ? s.column("kinetic_flank") : std::vector<double>{}, r.pileKinetic, flank);
    r.avalancheEnergy = std::move(sig.energy);
    r.avalancheSignalName = sig.name;
    r.avalancheFlank = sig.flank;
  }
  try {
    r.potentialNormalised = s.normalisedPotential();
    r.potentialNormalisedBy = "E_p(t = 0)";
  } catch (const std::exception& e) {
    const auto& ep = s.column("potential");
    const double top = ep.empty() ? 0.0 : *std::max_element(ep.begin(), ep.end());
    if (top > 0 && std::isfinite(top)) {
      for (double v : ep) r.potentialNormalised.push_back(v / top);
      r.potentialNormalisedBy = "max E_p";
    } else {
      note("normalised potential", e.what());
    }
  }

  // ---- pour and periods
  r.pour = attempt<PourInterval>([&] {
    if (r.time.size() < 2) throw AnalysisError("fewer than 2 samples");
    PourInterval p = detectPour(r.time, s.column("grains_funnel"), s.column("grains_stream"), s.column("grains_pile"));
    if (opt.feedUntilS > 0) {
      p.tEnd = std::min(opt.feedUntilS, r.time.back());
      p.method += "; a feed of single drops (fill.source \"apex\"): the pour runs to " +
                  std::string(opt.feedUntilS >= r.time.back() ? "the end of the series" : "the last insertion");
    }
    return p;
  });
  note("pour interval", r.pour.error);
  const double tp0 = r.pour.ok() ? r.pour.value->tStart : r.tStart;
  const double tp1 = r.pour.ok() ? r.pour.value->tEnd : r.tEnd;
  r.potentialLine = attempt<LineFit>([&] {
    std::vector<double> t, ep;
    const auto& all = s.column("potential");
    for (std::size_t k = 0; k < r.time.size(); ++k)
      if (r.time[k] >= tp0 && r.time[k] <= tp1) {
        t.push_back(r.time[k]);
        ep.push_back(all[k]);
      }
    if (t.size() < 3) throw AnalysisError("fewer than 3 samples in the pour");
    return fitLine(t, ep);
  });
  try {
    if (opt.periodTimes.size() >= 2) {
      r.periods.clear();
      for (const auto& p : periodsFromTimes(r.time, opt.periodTimes)) {
        PeriodResult pr;
        pr.period = p;
        r.periods.push_back(std::move(pr));
      }
      r.periodMethod = "given boundary times";
    } else if (!opt.periodTimes.empty()) {
      throw AnalysisError("period times need at least 2 boundaries");
    } else {
      for (const auto& p : equalPeriods(r.time, opt.periods, tp0, tp1)) {
        PeriodResult pr;
        pr.period = p;
        r.periods.push_back(std::move(pr));
      }
      r.periodMethod = std::to_string(opt.periods) + " equal parts of the pour";
    }
  } catch (const std::exception& e) {
    r.periodsError = e.what();
    note("periods", r.periodsError);
  }

  const bool havePilePotential = s.has("potential_pile");
  r.epDefinition = havePilePotential
                       ? "mean of potential_pile over the period (J)"
                       : "mean over the period of the potential energy released since t = 0, potential(0) - potential(t) (J); "
                         "energy.csv has no potential_pile column";
  const auto& pot = s.column("potential");

  std::vector<CollapseCurve> curves;
  for (std::size_t i = 0; i < r.periods.size(); ++i) {
    PeriodResult& p = r.periods[i];
    p.samples = p.period.size();
    const auto ekFull = slice(r.pileKinetic, p.period.begin, p.period.end);
    p.ek = decimate(ekFull, opt.maxFitSamples);
    p.ccdf = empiricalCcdf(p.ek, 300);
    p.blockLength = blockFor(p.ek);
    double ep = 0;
    for (std::size_t k = p.period.begin; k < p.period.end; ++k)
      ep += havePilePotential ? s.column("potential_pile")[k] : pot.front() - pot[k];
    p.ep = p.samples ? ep / static_cast<double>(p.samples) : 0.0;
    const std::string what = "period " + p.period.label;
    p.powerLaw = attempt<PowerLawFit>([&] {
      PowerLawOptions o;
      o.bootstrap = opt.bootstrap;
      o.blockLength = p.blockLength;
      o.seed = opt.seed + i;
      return fitPowerLaw(p.ek, o);
    });
    note(what + " power law", p.powerLaw.error);
    p.truncatedPareto = attempt<TruncatedParetoFit>([&] {
      TruncatedParetoOptions o;
      o.searchLowerCut = true;
      o.bootstrap = opt.bootstrap;
      o.blockLength = p.blockLength;
      o.seed = opt.seed + 100 + i;
      return fitTruncatedPareto(p.ek, o);
    });
    note(what + " truncated Pareto", p.truncatedPareto.error);
    p.phase = attempt<PhaseStats>([&] { return phaseStats(ekFull); });
    note(what + " phase statistics", p.phase.error);
    curves.push_back({p.period.label, p.ek, p.ep});
  }

  // ---- overall distribution (the whole pour)
  {
    std::vector<double> ek;
    for (std::size_t k = 0; k < r.time.size(); ++k)
      if (r.time[k] >= tp0 && r.time[k] <= tp1) ek.push_back(r.pileKinetic[k]);
    ek = decimate(ek, opt.maxFitSamples);
    r.overallCcdf = empiricalCcdf(ek, 400);
    r.overallBlockLength = blockFor(ek);
    r.overall = attempt<PowerLawFit>([&] {
      PowerLawOptions o;
      o.bootstrap = opt.bootstrap;
      o.blockLength = r.overallBlockLength;
      o.seed = opt.seed + 1000;
      return fitPowerLaw(ek, o);
    });
    note("overall power law", r.overall.error);
  }

  // ---- finite-size scaling
  r.collapse = attempt<CollapseFit>([&] {
    CollapseOptions o;
    o.bootstrap = opt.bootstrap;
    std::size_t bl = 1;
    for (const auto& p : r.periods) bl = std::max(bl, p.blockLength);
    o.blockLength = bl;
    o.seed = opt.seed + 2000;
    return fitCollapse(curves, o);
  });
  note("finite-size scaling", r.collapse.error);
  if (r.collapse.ok()) {
    try {
      r.spreadAtPaperD = collapseSpread(curves, PaperValues::D);
    } catch (const std::exception&) {
      r.spreadAtPaperD = std::nan("");
    }
  }

  // ---- spectra over the pour
  {
    std::size_t b = 0, e = r.time.size();
    while (b < e && r.time[b] < tp0) ++b;
    while (e > b && r.time[e - 1] > tp1) --e;
    for (const auto& d : kSpectra) {
      SpectrumResult sr = spectrumEntry(d);
      sr.spectrum = attempt<Spectrum>([&] {
        if (!(r.dt > 0)) throw AnalysisError("no sampling interval");
        const auto x = slice(s.column(d.column), b, e);
        return welchPsd(x, r.dt);
      });
      if (sr.spectrum.ok()) sr.slope = attempt<SlopeFit>([&] { return fitSpectralSlope(*sr.spectrum.value); });
      else sr.slope.error = sr.spectrum.error;
      note(std::string("spectrum ") + d.name, sr.slope.error);
      r.spectra.push_back(std::move(sr));
    }
  }

  // ---- avalanches over the pour, against a running baseline
  r.avalanches = attempt<AvalancheResult>([&] {
    const PourAvalanches p = detectPourAvalanches(r.time, r.avalancheEnergy, tp0, tp1, opt.avalanche);
    r.avalancheOffset = p.offset;
    r.avalancheWindow = p.window;
    r.avalancheMinSamples = p.minSamples;
    r.avalancheMethod = "signal: " + r.avalancheSignalName + "; " + describeAvalancheDefinition(p);
    r.avalancheMergeGapS = static_cast<double>(p.mergeGap) * p.dt;
    r.avalancheDefinition = p.definition;
    return p.result;
  });
  note("avalanches", r.avalanches.error);
  if (r.avalanches.ok()) r.avalancheEffects = eventEffects(s, r, *r.avalanches.value, tp0, opt.rimFallS);
  if (r.avalanches.ok()) {
    std::vector<double> sizes, durations;
    for (const auto& a : r.avalanches.value->events) {
      sizes.push_back(a.release);
      durations.push_back(a.duration);
    }
    PowerLawOptions o;
    o.minTail = 10;
    o.bootstrap = opt.bootstrap;
    o.seed = opt.seed + 3000;
    const std::string none = "no avalanches above the threshold " + num(r.avalanches.value->threshold) + " J";
    r.avalancheSizeFit = attempt<PowerLawFit>([&] {
      if (sizes.empty()) throw AnalysisError(none);
      return fitPowerLaw(sizes, o);
    });
    r.avalancheDurationFit = attempt<PowerLawFit>([&] {
      if (durations.empty()) throw AnalysisError(none);
      return fitPowerLaw(durations, o);
    });
    if (!r.avalancheSizeFit.ok()) r.messages.push_back("avalanche size power law: " + r.avalancheSizeFit.error);
  } else {
    r.avalancheSizeFit.error = r.avalancheDurationFit.error = "skipped: no avalanches";
  }

  r.frameIntervalS = opt.frameIntervalS;
  rimEventsOf(s, r, opt);
  addComparison(r);
  return r;
}

}  // namespace sp::analysis
