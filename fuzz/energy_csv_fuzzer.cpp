// libFuzzer target: any bytes as a run folder's energy.csv (the reader of
// `sandpile analyze`) and as its final_grains.csv. The only exception allowed
// out of the readers is InputError (file, line, column, message); what they
// accept must be finite, rectangular and (energy) strictly increasing in time.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "analysis/energy_series.h"
#include "analysis/run_folder.h"

namespace {

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "energy_csv_fuzzer: %s\n", what);
  std::abort();
}

void checkEnergy(std::string_view text) {
  using namespace sp::analysis;
  try {
    const EnergySeries s = parseEnergyCsv(text, "energy.csv");
    const std::vector<double>& t = s.time();
    for (std::size_t i = 0; i < t.size(); ++i) {
      if (!std::isfinite(t[i])) fail("a non-finite time was accepted");
      if (i > 0 && !(t[i] > t[i - 1])) fail("time does not increase");
    }
    for (const std::string& name : requiredEnergyColumns())
      for (double v : s.column(name))
        if (!std::isfinite(v)) fail("a non-finite value was accepted");
    try {
      (void)s.pileKinetic();
      (void)s.sampleInterval();
      (void)s.normalisedPotential();
    } catch (const AnalysisError&) {
    }
  } catch (const InputError& e) {
    if (std::string_view(e.what()).empty()) fail("an InputError without a message");
  }
}

void checkGrains(std::string_view text) {
  using namespace sp::analysis;
  try {
    const GrainPositions g = parseFinalGrainsCsv(text, "final_grains.csv");
    if (g.y.size() != g.x.size() || g.z.size() != g.x.size()) fail("grain columns differ in length");
    if (!g.region.empty() && g.region.size() != g.x.size()) fail("the region column differs in length");
  } catch (const InputError& e) {
    if (std::string_view(e.what()).empty()) fail("an InputError without a message");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  checkEnergy(text);
  checkGrains(text);
  return 0;
}
