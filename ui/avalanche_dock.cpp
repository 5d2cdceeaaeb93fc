#include "ui/avalanche_dock.h"

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLogValueAxis>
#include <QPushButton>
#include <QSpinBox>
#include <QTimer>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "ui/simulation.h"
#ifdef SANDPILE_HAVE_ANALYSIS
#include "analysis/avalanches.h"
#include "analysis/rim_events.h"
#include "analysis/number_format.h"
#include "analysis/periods.h"
#include "analysis/power_law_fit.h"
#include "analysis/truncated_pareto_fit.h"
#endif
#ifdef SANDPILE_HAVE_PLOT
#include "plot/chart_builder.h"
#include "ui/dock_chart.h"
#include "plot/plot_spec.h"
#endif

namespace sp::ui {

int AvalancheDistribution::fitted() const {
  return int(std::count_if(periods.begin(), periods.end(), [](const AvalanchePeriodFit& p) { return p.ok; }));
}

namespace {
// Events: analysis::detectPourAvalanches with the default
// AvalancheDefinition, the function and values `sandpile analyze` uses
// (analysis/report.cpp); fits need 20 E_k samples or 10 avalanche events per
// period.
constexpr std::size_t kMinSamples = 20, kMinEvents = 10;

QString fmt(double v, int prec = 3) { return QString::number(v, 'g', prec); }
}  // namespace

AvalancheDistribution computeAvalancheDistribution(const std::vector<EnergySample>& samples, AvalancheMagnitude magnitude,
                                                   int nPeriods, double landingEnergyJ) {
  AvalancheDistribution d;
#ifndef SANDPILE_HAVE_ANALYSIS
  (void)samples;
  (void)magnitude;
  (void)nPeriods;
  (void)landingEnergyJ;
  d.error = "the analysis module (analysis/) is not part of this build";
  return d;
#else
  using namespace sp::analysis;
  if (samples.size() < 3) {
    d.error = "too few samples (" + std::to_string(samples.size()) + "): run longer";
    return d;
  }
  std::vector<double> t, ek, flank, funnel, stream, pile;
  for (const EnergySample& e : samples) {
    t.push_back(e.timeS);
    ek.push_back(e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2]);
    flank.push_back(e.kineticFlankJ);
    funnel.push_back(e.grainsPerRegion[0]);
    stream.push_back(e.grainsPerRegion[1]);
    pile.push_back(e.grainsPerRegion[2]);
  }
  try {
    const PourInterval pour = detectPour(t, funnel, stream, pile);
    d.tStart = pour.tStart;
    d.tEnd = pour.tEnd;
    d.pourMethod = pour.method;
    const std::vector<Period> periods = equalPeriods(t, std::max(1, nPeriods), pour.tStart, pour.tEnd);
    // Avalanche events over the pour (always detected: the count is shown in both modes).
    std::vector<Avalanche> events;
    try {
      // the definition's signal: the flank's E_k (the same as analyze reads)
      AvalancheDefinition def;
      def.grainLandingEnergyJ = landingEnergyJ;
      const PourAvalanches a = detectPourAvalanches(t, flank, pour.tStart, pour.tEnd, def);
      events = a.result.events;
      d.threshold = a.result.threshold;
      d.definition = "signal: " + avalancheSignalName(true) + "; " + describeAvalancheDefinition(a);
    } catch (const std::exception&) {
      if (magnitude == AvalancheMagnitude::EventRelease) throw;
    }
    d.events = events.size();
    for (const Avalanche& a : events) {
      d.eventStarts.push_back(a.tStart);
      d.eventEnds.push_back(a.tEnd);
    }
    for (std::size_t i = 0; i < periods.size(); ++i) {
      const Period& p = periods[i];
      AvalanchePeriodFit f;
      f.label = p.label;
      f.tStart = p.tStart;
      f.tEnd = p.tEnd;
      std::vector<double> x;
      if (magnitude == AvalancheMagnitude::PileKineticSamples) {
        x.assign(ek.begin() + std::ptrdiff_t(p.begin), ek.begin() + std::ptrdiff_t(p.end));
      } else {
        const bool last = i + 1 == periods.size();
        for (const Avalanche& a : events)
          if (a.tStart >= p.tStart && (a.tStart < p.tEnd || (last && a.tStart <= p.tEnd))) x.push_back(a.release);
      }
      f.magnitudes = x.size();
      f.positive = std::size_t(std::count_if(x.begin(), x.end(), [](double v) { return std::isfinite(v) && v > 0; }));
      const Ccdf c = empiricalCcdf(x, 300);
      f.ccdfX = c.x;
      f.ccdfP = c.p;
      const std::size_t need = magnitude == AvalancheMagnitude::PileKineticSamples ? kMinSamples : kMinEvents;
      const char* what = magnitude == AvalancheMagnitude::PileKineticSamples ? "positive pile E_k samples" : "avalanche events";
      if (f.positive < need) {
        f.error = "too few " + std::string(what) + " (" + std::to_string(f.positive) + ", a fit needs " +
                  std::to_string(need) + ")";
      } else {
        try {
          TruncatedParetoOptions o;
          o.searchLowerCut = true;
          o.minTail = need;
          o.bootstrap = 0;  // the Fisher standard error; `sandpile analyze` adds the bootstrap interval
          const TruncatedParetoFit tp = fitTruncatedPareto(x, o);
          f.ok = true;
          f.b = tp.b;
          f.bStdErr = tp.bStdErr;
          f.emin = tp.emin;
          f.emax = tp.emax;
          f.ks = tp.ks;
          f.n = tp.n;
        } catch (const std::exception& ex) {
          f.error = ex.what();
        }
      }
      d.periods.push_back(std::move(f));
    }
  } catch (const std::exception& ex) {
    d.error = ex.what();
  }
  return d;
#endif
}

AvalancheDock::AvalancheDock(Simulation* sim, QWidget* parent) : QDockWidget("Avalanches", parent), sim_(sim) {
  setObjectName("avalancheDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  auto* top = new QHBoxLayout;
  magnitude_ = new QComboBox;
  magnitude_->setObjectName("avalancheMagnitude");
  magnitude_->addItem("pile E_k samples (the paper's P(E_k))");
  magnitude_->addItem("energy released per detected avalanche");
  magnitude_->setToolTip("What is counted: every sample of the pile's kinetic energy over the period (the paper's "
                         "frequency-magnitude distribution), or the energy released by each avalanche event as "
                         "`sandpile analyze` detects it (running median + 3 MAD-sigma; docs/analysis-report.md)");
  periods_ = new QSpinBox;
  periods_->setObjectName("avalanchePeriods");
  periods_->setRange(1, 8);
  periods_->setValue(4);
  periods_->setPrefix("periods: ");
  periods_->setToolTip("equal parts of the pour (first grain on the pile to funnel and stream empty)");
  auto* go = new QPushButton("Compute");
  go->setObjectName("computeAvalanches");
  top->addWidget(magnitude_, 1);
  top->addWidget(periods_);
  top->addWidget(go);
  layout->addLayout(top);
  chart_ = new QChart;
  chart_->setMargins(QMargins(4, 4, 4, 4));
  view_ = new QChartView(chart_);
  view_->setRenderHint(QPainter::Antialiasing);
  view_->setMinimumHeight(180);
  layout->addWidget(view_, 1);
  result_ = new QLabel("P(E_k ≥ x) per period with truncated Pareto fits (eq. 12), on demand.");
  result_->setObjectName("avalancheResult");
  result_->setWordWrap(true);
  result_->setTextInteractionFlags(Qt::TextSelectableByMouse);
  layout->addWidget(result_);
  live_ = new QLabel;
  live_->setObjectName("avalancheLive");
  live_->setWordWrap(true);
  live_->setToolTip("Grains lost over a bounded plate's rim, in events (removals within 0.1 s: the mass-loss events "
                    "of `sandpile analyze`), as the run goes");
  layout->insertWidget(0, live_);
  live_->hide();
  setWidget(body);
  connect(go, &QPushButton::clicked, this, [this] { compute(); });
  auto* timer = new QTimer(this);
  timer->setInterval(300);
  connect(timer, &QTimer::timeout, this, [this] {
    if (liveDirty_) updateLive();
  });
  timer->start();
  connect(sim_, &Simulation::samplesAdded, this, [this] { liveDirty_ = true; });
}

LiveMassLoss liveMassLoss(const std::vector<EnergySample>& samples, int minGrains) {
  LiveMassLoss m;
  m.minGrains = minGrains;
#ifndef SANDPILE_HAVE_ANALYSIS
  (void)samples;  // the events are the analysis module's: without it, no live line
  return m;
#else
  if (samples.size() < 2 || samples.back().removedGrains <= samples.front().removedGrains) return m;
  m.plate = true;
  std::vector<double> t, removed;
  t.reserve(samples.size());
  removed.reserve(samples.size());
  for (const EnergySample& e : samples) {
    if (!t.empty() && !(e.timeS > t.back())) continue;  // (a resumed series may repeat a time)
    t.push_back(e.timeS);
    removed.push_back(double(e.removedGrains));
  }
  analysis::RimEventOptions o;
  o.minGrains = std::size_t(minGrains);
  try {
    for (const analysis::RimEvent& e : analysis::detectRimEvents(t, removed, {}, o).events) {
      m.eventStarts.push_back(e.tStart);
      m.eventGrains.push_back(e.grainsLost);
    }
  } catch (const std::exception&) {  // a series it cannot read: no marks, never a crash
  }
  return m;
#endif
}

void AvalancheDock::updateLive() {
  liveDirty_ = false;
  const LiveMassLoss m = liveMassLoss(replay_.empty() ? sim_->samples() : replay_);
  if (!m.plate) {
    live_->hide();
    return;
  }
  QString text = QString("Mass lost over the plate's rim: %1 events of ≥ %2 grains so far").arg(m.eventStarts.size()).arg(m.minGrains);
  if (!m.eventStarts.empty())
    text += QString("; the last at t = %1 s (%2 grains)").arg(m.eventStarts.back(), 0, 'f', 2).arg(m.eventGrains.back());
  live_->setText(text + ".");
  live_->show();
}

bool AvalancheDock::compute() {
  const auto& s = replay_.empty() ? sim_->samples() : replay_;
  const auto mode = magnitude_->currentIndex() == 1 ? AvalancheMagnitude::EventRelease : AvalancheMagnitude::PileKineticSamples;
  last_ = computeAvalancheDistribution(s, mode, periods_->value(), replay_.empty() ? sim_->landingEnergyJ() : replayLandingJ_);
  const AvalancheDistribution& d = last_;
  result_->setToolTip(d.definition.empty() ? QString() : "Avalanche events: " + QString::fromStdString(d.definition) +
                                                             " (the definition `sandpile analyze` uses)");
  if (!d.error.empty()) {
    const QString why = QString::fromStdString(d.error);
    result_->setText(why.startsWith("too few") ? QString("Too few avalanches for a fit: %1.").arg(why)
                                               : QString("No distribution: %1.").arg(why));
    chart_->removeAllSeries();
    return false;
  }
  QStringList lines;
  const int fitted = d.fitted();
  if (fitted == 0) {
    const std::size_t have = std::accumulate(d.periods.begin(), d.periods.end(), std::size_t(0),
                                             [](std::size_t a, const AvalanchePeriodFit& p) { return a + p.positive; });
    lines << (mode == AvalancheMagnitude::EventRelease
                  ? QString("Too few avalanches for a fit: %1 events over the pour (%2 in the periods); each period "
                            "needs %3. Run longer or use fewer periods.")
                        .arg(d.events)
                        .arg(have)
                        .arg(kMinEvents)
                  : QString("Too few avalanches for a fit: %1 positive pile E_k samples over the pour; each period "
                            "needs %2. Run longer or use fewer periods.")
                        .arg(have)
                        .arg(kMinSamples));
  }
  lines << QString("Pour %1–%2 s (%3); %4 avalanche events above %5 J.")
               .arg(d.tStart, 0, 'g', 4)
               .arg(d.tEnd, 0, 'g', 4)
               .arg(QString::fromStdString(d.pourMethod).section(" (", 0, 0))
               .arg(d.events)
               .arg(fmt(d.threshold));
  for (const AvalanchePeriodFit& p : d.periods) {
    const QString head = QString("%1 (%2–%3 s, %4 values)")
                             .arg(QString::fromStdString(p.label))
                             .arg(p.tStart, 0, 'g', 3)
                             .arg(p.tEnd, 0, 'g', 3)
                             .arg(p.magnitudes);
    if (p.ok)
      lines << QString("%1: β = %2 ± %3, E_k %4–%5 J, n %6, KS %7")
                   .arg(head)
                   .arg(p.b, 0, 'f', 2)
                   .arg(p.bStdErr, 0, 'f', 2)
                   .arg(fmt(p.emin))
                   .arg(fmt(p.emax))
                   .arg(p.n)
                   .arg(p.ks, 0, 'f', 3);
    else
      lines << QString("%1: no fit, %2").arg(head, QString::fromStdString(p.error));
  }
  result_->setText(lines.join("\n"));
  plot(d);
  return fitted > 0;
}

void AvalancheDock::plot(const AvalancheDistribution& d) {
#if defined(SANDPILE_HAVE_PLOT) && defined(SANDPILE_HAVE_ANALYSIS)
  plot::PlotSpec spec;
  const bool events = magnitude_->currentIndex() == 1;
  spec.x = {events ? "released energy per avalanche (J)" : "pile kinetic energy E_k (J)", true, {}, {}};
  spec.y = {"P(E ≥ x)", true, {}, {}};
  spec.legend = plot::LegendPosition::Right;
  for (std::size_t i = 0; i < d.periods.size(); ++i) {
    const AvalanchePeriodFit& p = d.periods[i];
    if (p.ccdfX.empty()) continue;
    plot::Series points;
    points.name = p.label;
    points.style = plot::SeriesStyle::Scatter;
    points.markerSize = 4;
    points.color = plot::paletteColor(i);
    points.x = p.ccdfX;
    points.y = p.ccdfP;
    points.name = p.label + " (no fit)";
    points.inLegend = !p.ok;  // a fitted period is named by its line
    plot::dropUnplottable(points, true, true);
    spec.series.push_back(points);
    if (!p.ok || !(p.emax > p.emin)) continue;
    plot::Series line;  // eq. 12 scaled by the fitted share of the samples, as ccdf_periods.png
    line.name = QString("%1: β = %2 ± %3").arg(QString::fromStdString(p.label)).arg(p.b, 0, 'f', 2).arg(p.bStdErr, 0, 'f', 2).toStdString();
    line.style = plot::SeriesStyle::Line;
    line.width = 2;
    line.color = plot::paletteColor(i);
    const double frac = double(p.n) / double(std::max<std::size_t>(1, p.positive));
    for (int k = 0; k < 60; ++k) {
      const double x = p.emin * std::pow(p.emax / p.emin, k / 60.0);
      line.x.push_back(x);
      line.y.push_back(frac * analysis::truncatedParetoCcdf(x, p.b, p.emin, p.emax));
    }
    plot::dropUnplottable(line, true, true);
    spec.series.push_back(line);
  }
  showDockChart(view_, chart_, spec);
#else
  (void)d;
  result_->setText(result_->text() + "\n(The plot module plot/ is not part of this build: no figure.)");
#endif
}

}  // namespace sp::ui
