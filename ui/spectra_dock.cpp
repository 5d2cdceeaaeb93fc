#include "ui/spectra_dock.h"

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineSeries>
#include <QLogValueAxis>
#include <QPushButton>
#include <QScatterSeries>
#include <QVBoxLayout>
#include <cmath>
#include <vector>

#include "ui/simulation.h"
#ifdef SANDPILE_HAVE_ANALYSIS
#include "analysis/spectrum.h"
#endif
#ifdef SANDPILE_HAVE_PLOT
#include "plot/chart_builder.h"
#include "ui/dock_chart.h"
#include "plot/plot_spec.h"
#endif

namespace sp::ui {
namespace {

const char* kSeriesNames[] = {"pile E_k x", "pile E_k y", "pile E_k z", "pile E_k (x+y+z)", "stream E_k (x+y+z)",
                              "rotational E (x+y+z)", "potential E_p"};

double pick(const EnergySample& e, int which) {
  switch (which) {
    case 0: case 1: case 2: return e.kineticPileJ[which];
    case 3: return e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2];
    case 4: return e.kineticStreamJ[0] + e.kineticStreamJ[1] + e.kineticStreamJ[2];
    case 5: return e.rotationalJ[0] + e.rotationalJ[1] + e.rotationalJ[2];
    default: return e.potentialJ;
  }
}

}  // namespace

SpectraDock::SpectraDock(Simulation* sim, QWidget* parent) : QDockWidget("Spectra", parent), sim_(sim) {
  setObjectName("spectraDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  auto* top = new QHBoxLayout;
  series_ = new QComboBox;
  series_->setObjectName("spectrumSeries");
  for (const char* n : kSeriesNames) series_->addItem(n);
  auto* go = new QPushButton("Compute");
  go->setObjectName("computeSpectrum");
  top->addWidget(series_, 1);
  top->addWidget(go);
  layout->addLayout(top);
  chart_ = new QChart;
  chart_->setMargins(QMargins(4, 4, 4, 4));
  chart_->legend()->setAlignment(Qt::AlignBottom);
  view_ = new QChartView(chart_);
  view_->setRenderHint(QPainter::Antialiasing);
  view_->setMinimumHeight(180);
  layout->addWidget(view_, 1);
  result_ = new QLabel("Welch power spectrum of the run so far, on demand.");
  result_->setObjectName("spectrumResult");
  result_->setWordWrap(true);
  layout->addWidget(result_);
  setWidget(body);
  connect(go, &QPushButton::clicked, this, [this] { compute(); });
}

bool SpectraDock::compute() {
#ifndef SANDPILE_HAVE_ANALYSIS
  result_->setText("The analysis module (analysis/) is not part of this build: no spectra.");
  return false;
#else
  const auto& s = replay_.empty() ? sim_->samples() : replay_;
  const int which = series_->currentIndex();
  std::vector<double> x;
  x.reserve(s.size());
  for (const EnergySample& e : s) x.push_back(pick(e, which));
  if (x.size() < 64) {
    result_->setText(QString("Needs at least 64 samples; the run has %1. Run longer.").arg(x.size()));
    return false;
  }
  const double dt = (s.back().timeS - s.front().timeS) / double(s.size() - 1);
  try {
    const analysis::Spectrum sp = analysis::welchPsd(x, dt);
    const analysis::SlopeFit fit = analysis::fitSpectralSlope(sp);
    // The fitted line, log10 P = a + slope log10 f, through the centroid of the binned points.
    std::vector<double> fitF, fitP;
    if (!fit.binF.empty()) {
      double mx = 0, my = 0;
      for (size_t i = 0; i < fit.binF.size(); ++i) {
        mx += std::log10(fit.binF[i]);
        my += std::log10(fit.binPsd[i]);
      }
      mx /= double(fit.binF.size());
      my /= double(fit.binF.size());
      for (double f : {fit.fLow, fit.fHigh}) {
        fitF.push_back(f);
        fitP.push_back(std::pow(10.0, my + fit.slope * (std::log10(f) - mx)));
      }
    }
    const QString fitName = QString("fit: slope %1 ± %2 (%3)").arg(fit.slope, 0, 'f', 2).arg(fit.stdErr, 0, 'f', 2).arg(QString::fromStdString(fit.colour));
#ifdef SANDPILE_HAVE_PLOT
    // The analysis plot layer: log axes that cope with tiny energies (Qt Charts
    // treats ranges below ~1e-12 as empty; plot/ rescales and says so).
    plot::PlotSpec spec;
    spec.x = {"frequency (Hz)", true, {}, {}};
    spec.y = {"PSD (J²/Hz)", true, {}, {}};
    spec.legend = plot::LegendPosition::Bottom;
    plot::Series psdS;
    psdS.name = std::string("PSD of ") + kSeriesNames[which];
    psdS.color = "#0072b2";
    for (size_t i = 1; i < sp.f.size(); ++i) {
      psdS.x.push_back(sp.f[i]);
      psdS.y.push_back(sp.psd[i]);
    }
    plot::dropUnplottable(psdS, true, true);
    spec.series.push_back(psdS);
    plot::Series binS;
    binS.name = "log-binned (fitted)";
    binS.style = plot::SeriesStyle::Scatter;
    binS.color = "#000000";
    binS.markerSize = 5;
    binS.x = fit.binF;
    binS.y = fit.binPsd;
    plot::dropUnplottable(binS, true, true);
    spec.series.push_back(binS);
    plot::Series fitS;
    fitS.name = fitName.toStdString();
    fitS.style = plot::SeriesStyle::DashedLine;
    fitS.color = "#d55e00";
    fitS.width = 2.5;
    fitS.x = fitF;
    fitS.y = fitP;
    spec.series.push_back(fitS);
    showDockChart(view_, chart_, spec);
#else
    chart_->removeAllSeries();
    for (QAbstractAxis* a : chart_->axes()) {
      chart_->removeAxis(a);
      delete a;
    }
    auto* psd = new QLineSeries;
    psd->setName(QString("PSD of %1").arg(kSeriesNames[which]));
    psd->setColor(QColor("#0072b2"));
    for (size_t i = 1; i < sp.f.size(); ++i)
      if (sp.psd[i] > 0 && std::isfinite(sp.psd[i])) psd->append(sp.f[i], sp.psd[i]);
    auto* line = new QLineSeries;
    line->setName(fitName);
    QPen pen(QColor("#d55e00"));
    pen.setWidthF(2.5);
    pen.setStyle(Qt::DashLine);
    line->setPen(pen);
    for (size_t i = 0; i < fitF.size(); ++i) line->append(fitF[i], fitP[i]);
    chart_->addSeries(psd);
    chart_->addSeries(line);
    auto* ax = new QLogValueAxis;
    ax->setTitleText("frequency (Hz)");
    auto* ay = new QLogValueAxis;
    ay->setTitleText("PSD (J²/Hz)");
    ay->setLabelFormat("%.0e");
    chart_->addAxis(ax, Qt::AlignBottom);
    chart_->addAxis(ay, Qt::AlignLeft);
    for (auto* ser : {psd, line}) {
      ser->attachAxis(ax);
      ser->attachAxis(ay);
    }
#endif
    result_->setText(QString("%1: slope %2 ± %3 over %4–%5 Hz (%6 log bins, r² %7): %8 noise. %9 segments of %10 samples.")
                         .arg(kSeriesNames[which])
                         .arg(fit.slope, 0, 'f', 2)
                         .arg(fit.stdErr, 0, 'f', 2)
                         .arg(fit.fLow, 0, 'g', 3)
                         .arg(fit.fHigh, 0, 'g', 3)
                         .arg(fit.bins)
                         .arg(fit.r2, 0, 'f', 2)
                         .arg(QString::fromStdString(fit.colour))
                         .arg(sp.segments)
                         .arg(sp.segmentLength));
    return true;
  } catch (const std::exception& e) {
    result_->setText(QString("No spectrum: %1").arg(e.what()));
    return false;
  }
#endif
}

}  // namespace sp::ui
