#include "ui/energy_dock.h"

#include <QChart>
#include <QChartView>
#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QLineSeries>
#include <QScatterSeries>
#include <QTimer>
#include <QValueAxis>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>

#include "ui/avalanche_dock.h"
#include "ui/simulation.h"

namespace sp::ui {

EnergyDock::EnergyDock(Simulation* sim, QWidget* parent) : QDockWidget("Energy", parent), sim_(sim) {
  setObjectName("energyDock");
  auto* body = new QWidget;
  auto* layout = new QVBoxLayout(body);
  auto* top = new QHBoxLayout;
  top->addWidget(new QLabel("Pile kinetic energy:"));
  component_ = new QComboBox;
  component_->setObjectName("energyComponent");
  component_->addItems({"x + y + z", "x", "y", "z"});
  top->addWidget(component_);
  top->addStretch(1);
  layout->addLayout(top);

  chart_ = new QChart;
  chart_->setMargins(QMargins(4, 4, 4, 4));
  chart_->legend()->setAlignment(Qt::AlignBottom);
  potential_ = new QLineSeries;
  potential_->setName("E_p / max E_p");
  potential_->setColor(QColor("#0072b2"));
  kinetic_ = new QLineSeries;
  kinetic_->setName("pile E_k (J)");
  kinetic_->setColor(QColor("#d55e00"));
  massLoss_ = new QScatterSeries;
  massLoss_->setName("mass-loss events over the rim");
  massLoss_->setColor(QColor("#009e73"));
  massLoss_->setMarkerSize(8);
  chart_->addSeries(potential_);
  chart_->addSeries(kinetic_);
  chart_->addSeries(massLoss_);
  x_ = new QValueAxis;
  x_->setTitleText("time (s)");
  x_->setLabelFormat("%.3g");
  yPot_ = new QValueAxis;
  yPot_->setTitleText("E_p / max E_p");
  yPot_->setLabelFormat("%.3g");
  yPot_->setLinePenColor(potential_->color());
  yKin_ = new QValueAxis;
  yKin_->setTitleText("pile E_k (J)");
  yKin_->setLabelFormat("%.2e");
  yKin_->setLinePenColor(kinetic_->color());
  chart_->addAxis(x_, Qt::AlignBottom);
  chart_->addAxis(yPot_, Qt::AlignLeft);
  chart_->addAxis(yKin_, Qt::AlignRight);
  potential_->attachAxis(x_);
  potential_->attachAxis(yPot_);
  kinetic_->attachAxis(x_);
  kinetic_->attachAxis(yKin_);
  massLoss_->attachAxis(x_);
  massLoss_->attachAxis(yPot_);
  auto* view = new QChartView(chart_);
  view->setObjectName("energyChart");
  view->setRenderHint(QPainter::Antialiasing);
  view->setMinimumHeight(180);
  layout->addWidget(view, 1);
  setWidget(body);

  timer_ = new QTimer(this);
  timer_->setInterval(200);
  connect(timer_, &QTimer::timeout, this, [this] {
    if (dirty_) redraw();
  });
  timer_->start();
  connect(sim_, &Simulation::samplesAdded, this, [this] { dirty_ = true; });
  connect(sim_, &Simulation::statusChanged, this, [this] {
    if (sim_->samples().size() < size_t(potential_->count())) dirty_ = true;  // a reset
  });
  connect(component_, &QComboBox::currentIndexChanged, this, [this] {
    dirty_ = true;
    redraw();
  });
}

int EnergyDock::pointCount() const { return potential_->count(); }

int EnergyDock::massLossMarks() const { return massLoss_->count(); }

QVector<QPointF> EnergyDock::potentialPoints() const { return potential_->points(); }

void EnergyDock::setReplay(const std::vector<EnergySample>& samples) {
  replay_ = samples;
  dirty_ = true;
  redraw();
}

void EnergyDock::redraw() {
  dirty_ = false;
  const auto& s = replay_.empty() ? sim_->samples() : replay_;
  const size_t n = s.size();
  const size_t stride = std::max<size_t>(1, n / 4000);  // keeps redraws cheap for long runs
  QVector<QPointF> pot, kin;
  pot.reserve(int(n / stride + 2));
  kin.reserve(int(n / stride + 2));
  // Normalised by the largest E_p of the series: for a gate fill that is
  // E_p(0) (it only falls), for a continuous pour, which starts empty
  // (E_p(0) = 0), the peak the pour reached.
  double p0 = 0;
  for (const EnergySample& e : s) p0 = std::max(p0, e.potentialJ);
  const int c = component_->currentIndex();
  double kMax = 0, pMin = 1, pMax = 1;
  for (size_t i = 0; i < n; i += stride) {
    const EnergySample& e = s[i];
    const double p = p0 != 0 ? e.potentialJ / p0 : 0;
    const double k = c == 0 ? e.kineticPileJ[0] + e.kineticPileJ[1] + e.kineticPileJ[2] : e.kineticPileJ[c - 1];
    pot.append(QPointF(e.timeS, p));
    kin.append(QPointF(e.timeS, k));
    kMax = std::max(kMax, k);
    pMin = std::min(pMin, p);
    pMax = std::max(pMax, p);
    if (i + stride >= n && i + 1 != n) i = n - 1 - stride;  // always include the last sample
  }
  potential_->replace(pot);
  kinetic_->replace(kin);
  // A bounded plate: its mass-loss events as they happen, on the E_p line.
  QVector<QPointF> marks;
  const LiveMassLoss loss = liveMassLoss(s);
  for (double t : loss.eventStarts) {
    const auto at = std::lower_bound(s.begin(), s.end(), t, [](const EnergySample& e, double v) { return e.timeS < v; });
    if (at != s.end()) marks.append(QPointF(at->timeS, p0 != 0 ? at->potentialJ / p0 : 0));
  }
  massLoss_->replace(marks);
  massLoss_->setVisible(loss.plate);
  const double t1 = n > 0 ? std::max(s.back().timeS, 1e-6) : 1e-3;
  x_->setRange(n > 0 ? s.front().timeS : 0, t1);
  const double pad = std::max(0.02, 0.05 * (pMax - pMin));
  yPot_->setRange(std::min(0.0, pMin - pad), pMax + pad);
  yPot_->applyNiceNumbers();
  yKin_->setRange(0, kMax > 0 ? kMax * 1.08 : 1e-12);
}

}  // namespace sp::ui
