// The cost of writing a long run's energy.csv (docs/checkpoint-resume.md,
// "Disk budget"): rows sampled every 100 µs, flushed with the frame every
// 10 ms (100 rows a frame), for runs of 10^4 to 10^6 rows.
//   Appended: RunFolder, the rows of each frame appended and synced.
//   RewrittenEachFrame: the way energy.csv was written before (every row
//   kept in memory, the whole file rewritten atomically at each frame),
//   kept here to compare: its cost grows as the square of the run's length.
// Reported per row (items_per_second); a cost linear in the length shows as
// the same rate at every length.
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "io/atomic_file.h"
#include "io/run_writer.h"

namespace {

namespace fs = std::filesystem;
constexpr int kRowsPerFrame = 100;

sp::EnergySample sampleAt(std::int64_t i) {
  sp::EnergySample e;
  e.timeS = 1e-4 * double(i);
  e.potentialJ = 1.234567890123 + 1e-9 * double(i);
  e.kineticJ = 0.1 / double(i + 1);
  for (int a = 0; a < 3; ++a) e.kineticPileJ[a] = e.kineticStreamJ[a] = e.rotationalJ[a] = 1e-7 * double(a + 1) / double(i + 3);
  e.grainsPerRegion[2] = int(i % 6000);
  e.maxOverlapRatio = 0.0123456789;
  e.kineticFlankJ = 3.3e-8;
  return e;
}

fs::path scratch(const char* name) {
  const fs::path d = fs::path("bench-io-scratch") / (std::string(name) + "-" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

void Appended(benchmark::State& state) {
  const std::int64_t rows = state.range(0);
  for (auto _ : state) {
    state.PauseTiming();
    const fs::path d = scratch("appended");
    std::string error;
    auto folder = sp::io::RunFolder::create(d.string(), false, error);
    state.ResumeTiming();
    for (std::int64_t i = 0; i < rows; ++i) {
      folder->appendEnergy(sampleAt(i));
      if ((i + 1) % kRowsPerFrame == 0) folder->flushEnergy();
    }
    folder->flushEnergy();
    state.PauseTiming();
    state.counters["file_MB"] = double(fs::file_size(d / "energy.csv")) / 1e6;
    fs::remove_all(d);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * rows);
}

void RewrittenEachFrame(benchmark::State& state) {
  const std::int64_t rows = state.range(0);
  for (auto _ : state) {
    state.PauseTiming();
    const fs::path d = scratch("rewritten");
    fs::create_directories(d);
    state.ResumeTiming();
    std::vector<std::string> kept;
    const auto rewrite = [&] {
      std::string text = sp::io::energyCsvHeader();
      text += "\n";
      text.reserve(text.size() + kept.size() * 300);
      for (const std::string& row : kept) (text += row) += "\n";
      sp::io::writeFileAtomically((d / "energy.csv").string(), text);
    };
    for (std::int64_t i = 0; i < rows; ++i) {
      kept.push_back(sp::io::energyCsvRow(sampleAt(i)));
      if ((i + 1) % kRowsPerFrame == 0) rewrite();
    }
    rewrite();
    state.PauseTiming();
    fs::remove_all(d);
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * rows);
}

}  // namespace

BENCHMARK(Appended)->Arg(10000)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(RewrittenEachFrame)->Arg(10000)->Arg(30000)->Arg(100000)->Unit(benchmark::kMillisecond)->Iterations(1);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::error_code ec;
  fs::remove_all("bench-io-scratch", ec);  // the runs' folders, written in the working folder
  return 0;
}
