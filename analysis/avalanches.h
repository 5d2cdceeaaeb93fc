#pragma once
// Avalanche events: intervals where the pile's kinetic energy rises above a
// robust baseline, threshold = median + k * 1.4826 * MAD (a sigma for
// Gaussian noise), either of the whole series or running (median and MAD of
// a centred window, so that a slowly changing level, e.g. the stream feeding
// a growing pile, does not count as one long event). With peakK, a run
// above the threshold counts only if it reaches median + peakK * sigma (a
// hysteresis: the extent at k sigma, the confirmation at peakK sigma, so
// that correlated noise crossing k sigma is not an event); confirmed runs
// closer than the merge gap are one event (an unconfirmed run neither starts
// an event nor bridges two); an event must last minSamples. With clipPasses, the baseline is recomputed leaving out
// the samples above the previous pass's threshold. Each event has a duration, a peak, the energy released
// (peak above the baseline, J), the sum of its increases (J) and the excess
// (time integral of E_k - median over the event, J s).
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "analysis/stats.h"

namespace sp::analysis {

struct AvalancheOptions {
  double k = 3.0;              // threshold multiple of the scaled MAD
  std::size_t minSamples = 2;  // shorter runs above threshold are ignored
  std::size_t mergeGap = 0;    // runs separated by <= this many samples merge
  std::size_t window = 0;      // running baseline over this many samples (0: whole series)
  double peakK = 0;            // keep an event only if its peak exceeds median + peakK * sigma (0: no such test)
  std::size_t clipPasses = 0;  // passes that recompute the baseline without the samples above the threshold
  double minRelease = 0;       // events releasing less (peak - baseline, J) are dropped
};

struct Avalanche {
  std::size_t begin = 0, end = 0;  // samples [begin, end)
  double tStart = 0, tEnd = 0, duration = 0;
  double peak = 0;      // largest E_k in the event (J)
  double release = 0;   // peak - baseline median at the peak: the energy released above the steady level (J)
  double increase = 0;  // sum of the increases of E_k inside the event, the rise across the threshold included (J)
  double excess = 0;    // integral of E_k - baseline median over the event (J s)
  double peakSigmas = 0;  // (peak - baseline) / sigma at the peak
};

struct AvalancheResult {
  // whole-series values; with a running baseline, the medians over the series
  double median = 0, mad = 0, sigma = 0, threshold = 0;
  std::vector<double> thresholdSeries;  // per sample (running baseline only)
  // the largest excursion above the baseline of any run above the threshold,
  // kept or not (in sigmas, and its time): how close the pour came to an event
  double maxPeakSigmas = 0, maxPeakTime = 0;
  // and the largest energy any such run released above its baseline (J):
  // where the baseline is silent (sleeping grains: E_k exactly 0), a single
  // grain is millions of sigmas, and the size floor is what decides
  double maxRelease = 0;
  std::vector<Avalanche> events;
};

// Throws AnalysisError on mismatched lengths, fewer than 3 samples, or a
// constant series.
AvalancheResult detectAvalanches(std::span<const double> time, std::span<const double> ek,
                                 const AvalancheOptions& opt = {});

// The one definition of an avalanche that `sandpile analyze` (report.cpp) and
// the GUI's Avalanches dock both use (docs/analysis-report.md, "Avalanches"):
// the flank's kinetic energy (avalancheSignal below) over the pour [tStart, tEnd], a running baseline of
// windowS seconds (in samples: windowS / dt rounded, made odd; dt the median
// sample interval over the pour), threshold median + k * 1.4826 * MAD; runs
// above it whose peak reaches median + peakK * 1.4826 * MAD, merged when
// separated by at most mergeGapS seconds (in samples: rounded down), events
// of at least minSamples samples and minDurationS seconds (in samples:
// rounded up); the median and MAD are taken again
// (clipPasses times) without the samples above the previous threshold, so
// that a long event does not raise its own baseline.
struct AvalancheDefinition {
  double k = 3.0;              // the event's extent: E_k above median + k sigma
  double peakK = 5.0;          // and its peak above median + peakK sigma
  double windowS = 0.2;        // running baseline (0: the whole pour's median and MAD)
  std::size_t minSamples = 2;
  // An avalanche is "the build-up and dissipation of energy over a larger
  // number of consecutive time-steps" (the paper's Discussion): an event
  // shorter than this is one grain's landing or bounce (0.2-1.8 ms in the
  // slow-feed pours of docs/calibration.md), not a flank flow.
  double minDurationS = 0.003;
  // An avalanche moves many grains: it must release at least minGrainLandings
  // times one grain's landing energy m g h of the run's scene (J; solver/fill.h
  // grainLandingEnergyJ, which `sandpile analyze` and the dock set; 0: unknown,
  // no floor). At slow feed the noise is so small that one grain running out
  // over the flank passes the sigma tests.
  double grainLandingEnergyJ = 0;
  double minGrainLandings = 10;
  double minReleaseJ() const { return minGrainLandings * grainLandingEnergyJ; }
  double mergeGapS = 0.002;    // a dip below the threshold of at most this long does not split an event
  std::size_t clipPasses = 1;  // the baseline again without the first pass's events (a long event would raise it)
};

struct PourAvalanches {
  AvalancheResult result;      // event indices relative to `offset`, times absolute
  std::size_t offset = 0;      // index in the full series of the first pour sample
  std::size_t window = 0;      // running window in samples (0: whole pour)
  std::size_t mergeGap = 0;    // samples
  std::size_t minSamples = 0;  // shortest event in samples (from minSamples and minDurationS)
  double dt = 0;               // median sample interval over the pour (s)
  double tStart = 0, tEnd = 0; // the pour
  AvalancheDefinition definition;
};

// Throws AnalysisError when the pour holds fewer than 3 samples, the time
// axis is not increasing, or the energy is constant over the pour.
PourAvalanches detectPourAvalanches(std::span<const double> time, std::span<const double> ek, double tStart, double tEnd,
                                    const AvalancheDefinition& def = {});

// The series the definition reads: energy.csv's kinetic_flank (the pile
// grains outside the stream's impact zone, solver/fill.h ImpactZone), so that
// the grains still landing from the stream, 50-70 % of the whole pile's E_k in
// the paper pour, do not hide the flank's flows; a run folder written before
// that column existed falls back to the whole pile's E_k (flank == false).
struct AvalancheSignal {
  std::vector<double> energy;
  bool flank = false;
  std::string name;  // what the report and the dock call it
};
AvalancheSignal avalancheSignal(std::vector<double> flankKinetic, std::vector<double> pileKinetic, bool haveFlank);
std::string avalancheSignalName(bool flank);

// One sentence naming the definition with its numbers (report and dock).
std::string describeAvalancheDefinition(const PourAvalanches& a);

}  // namespace sp::analysis
