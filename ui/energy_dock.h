#pragma once
// Energy plot panel (Qt Charts): the live normalised potential energy
// E_p / max E_p (left axis; E_p(0) for a gate fill) and the pile's kinetic energy (right axis), total
// or one axis, as the run goes. Redrawn at most five times a second.
#include <QDockWidget>
#include <QPointF>
#include <QVector>
#include <vector>

#include "solver/backend.h"

class QChart;
class QComboBox;
class QLineSeries;
class QScatterSeries;
class QTimer;
class QValueAxis;

namespace sp::ui {

class Simulation;

class EnergyDock : public QDockWidget {
  Q_OBJECT
 public:
  EnergyDock(Simulation* sim, QWidget* parent = nullptr);
  /// Points now in the two series (tests).
  int pointCount() const;
  /// Mass-loss events marked (tests).
  int massLossMarks() const;
  /// The normalised potential-energy series as drawn (tests).
  QVector<QPointF> potentialPoints() const;
  void redraw();
  /// Shows a replayed run's samples instead of the live run's (empty: back to live).
  void setReplay(const std::vector<EnergySample>& samples);

 private:
  Simulation* sim_;
  QComboBox* component_;
  QChart* chart_;
  QLineSeries *potential_, *kinetic_;
  QScatterSeries* massLoss_;  // mass-loss events over a plate's rim, on the E_p line
  QValueAxis *x_, *yPot_, *yKin_;
  QTimer* timer_;
  bool dirty_ = true;
  std::vector<EnergySample> replay_;
};

}  // namespace sp::ui
