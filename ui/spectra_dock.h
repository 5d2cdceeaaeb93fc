#pragma once
// Spectra panel: the power spectrum (analysis/spectrum.h, Welch) of one
// series of the current run, with the fitted log-log slope and its noise
// colour, computed when asked (not live).
#include <QDockWidget>
#include <vector>

#include "solver/backend.h"

class QChart;
class QChartView;
class QComboBox;
class QLabel;

namespace sp::ui {

class Simulation;

class SpectraDock : public QDockWidget {
  Q_OBJECT
 public:
  SpectraDock(Simulation* sim, QWidget* parent = nullptr);
  /// Computes and plots; returns false (and says why in the panel) when it cannot.
  bool compute();
  QLabel* result() const { return result_; }
  /// Uses a replayed run's samples instead of the live run's (empty: back to live).
  void setReplay(const std::vector<EnergySample>& samples) { replay_ = samples; }

 private:
  Simulation* sim_;
  QComboBox* series_;
  QChart* chart_;
  QChartView* view_;
  QLabel* result_;
  std::vector<EnergySample> replay_;
};

}  // namespace sp::ui
