#pragma once
// Spectra panel: the power spectrum (analysis/spectrum.h, Welch) of one
// series of the current run, with the fitted log-log slope and its noise
// colour, computed when asked (not live).
#include <QDockWidget>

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

 private:
  Simulation* sim_;
  QComboBox* series_;
  QChart* chart_;
  QChartView* view_;
  QLabel* result_;
};

}  // namespace sp::ui
