#pragma once
// Avalanches panel: P(E_k >= x), the frequency-magnitude distribution of the
// pile's kinetic energy over periods I..N of the pour (the paper's Fig. 4,
// as `sandpile analyze` draws it in ccdf_periods.png), with the
// upper-truncated Pareto fit of each period (analysis/truncated_pareto_fit.h:
// beta of eq. 12 +- its Fisher standard error, E_k,min, E_k,max). The
// magnitude is either every pile E_k sample (the paper's way) or the energy
// released by each detected avalanche event (analysis::detectPourAvalanches
// with the default AvalancheDefinition: the one definition `sandpile analyze`
// uses, docs/analysis-report.md). Computed when asked, on the live run or a
// replayed one.
#include <QDockWidget>
#include <string>
#include <vector>

#include "solver/backend.h"

class QChart;
class QChartView;
class QComboBox;
class QLabel;
class QSpinBox;

namespace sp::ui {

class Simulation;

enum class AvalancheMagnitude { PileKineticSamples, EventRelease };

struct AvalanchePeriodFit {
  std::string label;  // "I", "II", ...
  double tStart = 0, tEnd = 0;
  std::size_t magnitudes = 0;        // values in the period (E_k samples or events)
  std::vector<double> ccdfX, ccdfP;  // empirical P(E >= x)
  bool ok = false;
  std::string error;                 // why there is no fit
  double b = 0, bStdErr = 0, emin = 0, emax = 0, ks = 0;
  std::size_t n = 0;                 // values above the chosen E_k,min (fitted)
  std::size_t positive = 0;          // positive values (the CCDF's denominator)
};

struct AvalancheDistribution {
  std::vector<AvalanchePeriodFit> periods;
  double tStart = 0, tEnd = 0;       // the pour
  std::string pourMethod;
  std::size_t events = 0;            // detected avalanche events over the pour
  double threshold = 0;              // their threshold (J, median over the pour)
  std::string definition;            // analysis::describeAvalancheDefinition, as in report.md
  std::vector<double> eventStarts, eventEnds;  // each event's interval (s), as report.json's events
  std::string error;                 // set when nothing could be computed
  int fitted() const;
};

/// Held's signal as the run goes (a bounded plate): the mass-loss events over
/// the rim so far (analysis/rim_events.h, the definition `sandpile analyze`
/// uses, counted from t = 0), those of at least minGrains.
struct LiveMassLoss {
  bool plate = false;                // some grain has left the domain
  std::vector<double> eventStarts;   // of the events of >= minGrains (s)
  std::vector<int> eventGrains;
  int minGrains = 2;
};
LiveMassLoss liveMassLoss(const std::vector<EnergySample>& samples, int minGrains = 2);

/// The analysis behind the panel, on plain samples (tests call it directly).
// landingEnergyJ: one grain's landing energy m g h of the scene (solver/fill.h);
// events must release AvalancheDefinition::minGrainLandings of them, as in `sandpile analyze`.
AvalancheDistribution computeAvalancheDistribution(const std::vector<EnergySample>& samples, AvalancheMagnitude magnitude,
                                                   int periods, double landingEnergyJ = 0);

class AvalancheDock : public QDockWidget {
  Q_OBJECT
 public:
  AvalancheDock(Simulation* sim, QWidget* parent = nullptr);
  /// Computes and plots; false (and the panel says why) when no period could be fitted.
  bool compute();
  QLabel* result() const { return result_; }
  QComboBox* magnitude() const { return magnitude_; }
  QSpinBox* periods() const { return periods_; }
  QChart* chart() const { return chart_; }
  /// The live line: mass-loss events so far, updated as samples arrive.
  QLabel* live() const { return live_; }
  void updateLive();
  const AvalancheDistribution& last() const { return last_; }
  /// A replayed run folder's samples and its scene's grain landing energy
  /// (J; 0 when the folder has no scene.json): the size floor of its events.
  void setReplay(const std::vector<EnergySample>& samples, double landingEnergyJ = 0) {
    replay_ = samples;
    replayLandingJ_ = landingEnergyJ;
  }

 private:
  void plot(const AvalancheDistribution& d);

  Simulation* sim_;
  QComboBox* magnitude_;
  QSpinBox* periods_;
  QChart* chart_;
  QChartView* view_;
  QLabel* result_;
  QLabel* live_;
  bool liveDirty_ = true;
  std::vector<EnergySample> replay_;
  double replayLandingJ_ = 0;
  AvalancheDistribution last_;
};

}  // namespace sp::ui
