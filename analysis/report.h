#pragma once
// The analysis report of one run: every analysis of design.md section 4 run
// on an EnergySeries (and the final grain positions when there are any),
// each with its own status so one failure never stops the others; and its
// JSON and markdown text (schema and methods: docs/analysis-report.md).
// No files here: run_folder reads the inputs and writes the outputs.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "analysis/angle_of_repose.h"
#include "analysis/avalanches.h"
#include "analysis/rim_events.h"
#include "analysis/energy_series.h"
#include "analysis/finite_size_scaling.h"
#include "analysis/flank_check.h"
#include "analysis/periods.h"
#include "analysis/phase_plots.h"
#include "analysis/power_law_fit.h"
#include "analysis/spectrum.h"
#include "analysis/truncated_pareto_fit.h"

namespace sp::analysis {

inline constexpr int kReportSchemaVersion = 1;

struct ReportOptions {
  int periods = 4;
  std::vector<double> periodTimes;  // boundaries; overrides periods when >= 2
  std::size_t maxFitSamples = 20000;  // longer series are decimated for the fits
  std::size_t bootstrap = 100;
  AvalancheDefinition avalanche;  // the one definition (analysis/avalanches.h), shared with the GUI
  std::uint64_t seed = 20240601;
  /// How long after an event's end grains that it pushed over a bounded
  /// plate's rim are still counted as its losses (their fall to the domain's
  /// bottom) [s]; `sandpile analyze` sets it from the run's scene.
  double rimFallS = 0.05;
  /// Mass-loss events (analysis/rim_events.h) are counted from this time on
  /// (the pile's build-up before it); `sandpile analyze` sets it from the scene.
  RimEventOptions rimEvents;
  /// The run's frame interval [s] (frame k at k times it), for the frames
  /// that bracket each mass-loss event; 0: unknown, none named.
  double frameIntervalS = 0;
  /// A feed that drops its grains one at a time (fill.source "apex"): its
  /// stream is empty between drops, so the pour is taken to run from the
  /// first grain on the pile to the end of the series (or this time, if
  /// earlier) instead of ending at the first empty stream [s]; 0: off.
  double feedUntilS = 0;
};

/// What an avalanche event did besides releasing kinetic energy.
struct EventEffects {
  double waitingS = 0;         // quiet time before it: from the previous event's end (or the pour's start) [s]
  double potentialDropJ = 0;   // E_p at its start minus the least E_p until its end [J]
  // With energy.csv's removed_grains and pile_mass (a bounded plate):
  double grainsLost = 0;       // grains removed from its start to rimFallS after its end
  double pileMassDropKg = 0;   // pile_mass at its start minus the least pile_mass until rimFallS after its end [kg]
};

struct PeriodResult {
  Period period;
  double ep = 0;  // the size variable used for the collapse (J)
  std::size_t samples = 0;
  std::vector<double> ek;  // pile kinetic energy samples of the period (decimated)
  Ccdf ccdf;
  std::size_t blockLength = 1;
  Outcome<PowerLawFit> powerLaw;
  Outcome<TruncatedParetoFit> truncatedPareto;
  Outcome<PhaseStats> phase;
};

struct SpectrumResult {
  std::string name;        // e.g. "pile_x"
  std::string column;      // energy.csv column
  std::string group;       // "pile", "stream", "rotation"
  std::string paperColour; // the paper's reading
  Outcome<Spectrum> spectrum;
  Outcome<SlopeFit> slope;
};

struct ComparisonRow {
  std::string quantity;
  std::string paper;
  std::string ours;
  std::string verdict;  // "agrees", "differs", "not available"
  std::string note;
};

struct FigureEntry {
  std::string file, title;
};

struct Report;
/// Fills the rimSlope fields from report.flank and report.rimEvents (after
/// the flank check; a no-op without either).
void addRimSlopeChanges(Report& r);

struct Report {
  std::string runDir;
  std::vector<std::string> messages;  // warnings and errors, in order

  // inputs
  std::string energyStatus = "missing", energyMessage;
  std::vector<std::string> energyColumns;
  std::size_t samples = 0;
  double tStart = 0, tEnd = 0, dt = 0;
  std::string grainsStatus = "missing", grainsMessage;
  std::size_t grains = 0;

  // series for the figures (full resolution)
  std::vector<double> time, potentialNormalised, pileKinetic;
  // E_p / E_p(t = 0) for a funnel filled at t = 0 (the paper's case);
  // E_p / max E_p when E_p(0) = 0 (fill.mode "continuous": the grains are
  // inserted over the pour), as the GUI's Energy panel draws it
  std::string potentialNormalisedBy;
  // a line fitted to E_p over the pour: the paper's "constant grain
  // throughput leads to a linear decrease in potential energy"
  Outcome<LineFit> potentialLine;
  // what the avalanche definition reads (analysis/avalanches.h, avalancheSignal):
  // the flank's E_k, or the pile's for a folder without kinetic_flank
  std::vector<double> avalancheEnergy;
  std::string avalancheSignalName;
  bool avalancheFlank = false;
  Outcome<PourInterval> pour;
  std::string periodMethod;
  std::vector<PeriodResult> periods;
  std::string periodsError;

  Outcome<PowerLawFit> overall;
  Ccdf overallCcdf;
  std::size_t overallBlockLength = 1;

  std::string epDefinition;
  Outcome<CollapseFit> collapse;
  double spreadAtPaperD = 0;

  std::vector<SpectrumResult> spectra;

  Outcome<AvalancheResult> avalanches;
  std::size_t avalancheOffset = 0;  // sample index where the avalanche analysis starts (the pour)
  std::size_t avalancheWindow = 0;  // samples
  std::size_t avalancheMinSamples = 0;  // the shortest event, samples
  std::string avalancheMethod;      // describeAvalancheDefinition
  double avalancheMergeGapS = 0;    // merge gap in s (samples * dt)
  AvalancheDefinition avalancheDefinition;
  Outcome<PowerLawFit> avalancheSizeFit;
  Outcome<PowerLawFit> avalancheDurationFit;
  // Mass lost over a bounded plate's rim (energy.csv's removed_grains):
  // Held's signal. Events of every size, the sizes' fits over the events of
  // at least rimFitMinGrains, and the counts at several size thresholds.
  Outcome<RimEventResult> rimEvents;
  std::vector<double> pileMass;  // energy.csv's pile_mass (kg), when present
  int rimFitMinGrains = 2;
  MassLossFits rimFits;  // of the events of >= rimFitMinGrains (sizes: grains lost; drops: E_p, J)
  std::vector<std::pair<int, std::size_t>> rimCountsByThreshold;  // (min grains, events)
  // How the counts move with the gap that joins removals into one event:
  // (gap s, events of >= 1, >= 5 and >= 10 grains).
  struct RimGapCount {
    double gapS = 0;
    std::size_t all = 0, five = 0, ten = 0;
  };
  std::vector<RimGapCount> rimCountsByGap;
  // With the flank check's per-frame slope: the pile's slope in the frames
  // before and after each mass-loss event (NaN where a frame has no fit),
  // and over the events of at least rimSlopeMinGrains the mean drop with a
  // 95 % Student-t interval against the same over all
  // pairs of frames as far apart (the noise of the slope fit): the angle an
  // event releases, delta = theta_before - theta_after.
  std::vector<double> rimSlopeBeforeDeg, rimSlopeAfterDeg;  // per event, as rimEvents
  int rimSlopeMinGrains = 10;
  MeanInterval rimSlopeDrop, rimSlopeControl;  // deg; n: events, pairs
  // The same in the azimuthal wedge (FlankOptions::wedges, wedgeAnglesDeg)
  // nearest the direction in which the event's grains left the plate (the
  // sum of their azimuths' unit vectors, FlankInterval::lostCos/lostSin, from
  // the frame before to the frame after): a slide is a tongue of one flank,
  // which the pile's mean slope averages away over the sides it did not
  // touch. Before: the wedge's angle in the frame before (theta_m); the drop
  // (delta): the sum of its changes over the intervals between, each
  // measured with one geometry (FlankInterval::wedgeChangeDeg: only the
  // surface that changed counts); after: before less the drop (theta_r).
  // Over the events of at least rimSlopeMinGrains, against the same rule on
  // every pair of frames as far apart that overlaps no such event and saw a
  // grain leave (what a grain or two falling over the rim takes away).
  std::vector<int> rimWedgeOfEvent;                         // per event, as rimEvents; -1: no grain seen leaving
  std::vector<double> rimWedgeBeforeDeg, rimWedgeAfterDeg;  // per event, NaN where not fitted
  MeanInterval rimWedgeBefore, rimWedgeAfter, rimWedgeDrop, rimWedgeControl;  // deg; n: events, pairs
  std::vector<EventEffects> avalancheEffects;  // one per event, in order
  bool avalancheRimColumns = false;            // energy.csv has removed_grains and pile_mass
  double rimFallS = 0;                         // ReportOptions::rimFallS as used
  double frameIntervalS = 0;                   // ReportOptions::frameIntervalS

  Outcome<AngleOfRepose> angle;

  // The frame-based check of the avalanches (analysis/flank_check.h); set by
  // `sandpile analyze` from the run folder's frames, not by buildReport. Not
  // part of status(): the frames are an optional input.
  Outcome<FlankCheck> flank;

  std::vector<ComparisonRow> comparison;
  std::vector<FigureEntry> figures;

  // "ok": every analysis ran; "partial": some did not; "failed": no energy data.
  std::string status() const;
};

// series may be null (energy.csv missing or malformed: energyError says why);
// grains may be null (final_grains.csv missing: grainsMessage says why).
Report buildReport(const EnergySeries* series, const std::string& energyError, const GrainPositions* grains,
                   const std::string& grainsMessage, const ReportOptions& opt = {});

std::string reportJson(const Report& r);
std::string reportMarkdown(const Report& r);

// Paper values (Results section of the reference).
struct PaperValues {
  static constexpr double angleOfReposeDeg = 34.0;
  static constexpr double betaOverall = -0.78;
  static constexpr double betaPeriods[4] = {0.21, 0.16, -0.29, -0.81};
  static constexpr double D = 0.56;
};

}  // namespace sp::analysis
