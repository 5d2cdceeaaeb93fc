// `sandpile run` killed with SIGKILL at random moments: the folder
// it leaves must parse completely (energy.csv whole rows, the .pvd lists only
// complete frames, run.json valid), `sandpile analyze` must read it, and the
// GUI's replay must open it (sandpile-gui --replay, when built). Every file of
// a run is written to a temporary name and renamed (io/atomic_file.h), so a
// kill leaves the old or the new version of each, never half of one.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include "cli_runner.h"
#include "run_folder_check.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace sp {
namespace {

// ~90 grains pouring for a long time, a frame every 0.5 ms: files are rewritten many times a second.
json pourScene() {
  json j = json::parse(test::readAll(fs::path(SANDPILE_SOURCE_DIR) / "tests/ui/scenes/small_funnel.json"));
  j["name"] = "killed";
  for (auto& layer : j["fill"]["layers"]) layer["grain_count"] = 30;
  j["integration"]["frame_interval_s"] = 5e-4;
  j["integration"]["duration_s"] = 10;
  return j;
}

test::Result shell(const std::string& cmd) {
  test::Result r{0, ""};
  FILE* p = popen(cmd.c_str(), "r");
  char buf[4096];
  while (fgets(buf, sizeof buf, p)) r.output += buf;
  const int status = pclose(p);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

bool haveXvfb() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

TEST(RunKilled, EveryFileOfTheFolderParsesAndAnalyzeAndReplayReadIt) {
  const fs::path root = test::tempDir("sandpile-kill-", "run");
  fs::create_directories(root);
  const fs::path scene = root / "pour.json";
  std::ofstream(scene) << pourScene().dump(2);
  const fs::path dir = root / "out";
  std::mt19937 rng(14);
  std::uniform_int_distribution<int> delayMs(30, 2500);
  int withFrames = 0, analyzed = 0, replayed = 0;
  const int trials = 8;
  for (int t = 0; t < trials; ++t) {
    const int ms = delayMs(rng);
    // --force: the folder of the previous killed run is replaced (its leftovers too).
    const pid_t pid = test::startDetached({SANDPILE_EXE, "run", scene.string(), "-o", dir.string(), "--force", "--threads", "1", "--quiet"});
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::milliseconds(ms));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const std::string label = "killed after " + std::to_string(ms) + " ms (trial " + std::to_string(t) + "), folder " + dir.string();
    ASSERT_TRUE(WIFSIGNALED(status)) << "the run ended before the kill: " << label;

    const test::FolderCheck c = test::checkRunFolder(dir);
    for (const std::string& p : c.problems) ADD_FAILURE() << p << "\n" << label;
    if (c.hasRunJson) {
      EXPECT_EQ(c.status, "running") << label;
    }
    if (c.frames > 0) ++withFrames;
    std::printf("%s: %zu frames, %zu energy rows, run.json %s\n", label.c_str(), c.frames, c.energyRows,
                c.hasRunJson ? "present" : "absent");

    const test::Result a = test::run("analyze " + dir.string() + " --quiet");
    if (fs::exists(dir / "energy.csv")) {
      EXPECT_EQ(a.code, 0) << label << "\n" << a.output;
      if (a.code == 0) ++analyzed;
    } else {
      EXPECT_EQ(a.code, 2) << label << "\n" << a.output;
      EXPECT_NE(a.output.find("energy.csv"), std::string::npos) << a.output;
    }
#ifdef SANDPILE_GUI_EXE
    if (haveXvfb()) {
      const std::string png = (root / ("replay" + std::to_string(t) + ".png")).string();
      const test::Result g = shell("QT_QPA_PLATFORM=xcb xvfb-run -a -s '-screen 0 1280x800x24 -nolisten tcp' " +
                                   std::string(SANDPILE_GUI_EXE) + " --replay " + dir.string() +
                                   " --frame -1 --size 800x600 --screenshot " + png + " 2>&1");
      if (c.frames > 0) {
        EXPECT_EQ(g.code, 0) << "the GUI's replay did not open it: " << label << "\n" << g.output;
        EXPECT_TRUE(fs::exists(png)) << label;
        if (g.code == 0) ++replayed;
      } else {
        EXPECT_EQ(g.code, 2) << "no frames yet: the GUI must say so (exit 2): " << label << "\n" << g.output;
      }
    }
#endif
  }
  EXPECT_GE(withFrames, trials / 2) << "most kills should land after the first frames";
  EXPECT_GE(analyzed, trials / 2);
  std::printf("%d kills: %d left frames, %d analysed, %d replayed in the GUI\n", trials, withFrames, analyzed, replayed);
  if (!HasFailure()) fs::remove_all(root);
}

}  // namespace
}  // namespace sp
