// `sandpile run --resume DIR`: a run killed with SIGKILL at
// random moments (also while it is resuming) and resumed from its last
// checkpoint ends with the same bytes as an uninterrupted run: energy.csv
// without a gap or a duplicate row, every frame, the .pvd, final_grains.csv.
// --duration extends a finished run as if it had been that long from the
// start. Bad uses exit 2 and change nothing.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli_runner.h"

namespace fs = std::filesystem;
using nlohmann::json;

namespace sp {
namespace {

std::string readAll(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// ~90 grains with tangential springs and rolling springs (history to carry),
// a frame (and checkpoint) every 5 ms.
json resumeScene(double durationS) {
  json j = json::parse(readAll(fs::path(SANDPILE_SOURCE_DIR) / "tests/ui/scenes/small_funnel.json"));
  j["name"] = "resume";
  j["contact"]["tangential"] = "mindlin";
  j["contact"]["rolling"] = "epsd";
  j["contact"]["damping"] = "restitution";
  j["pairs"]["grain_floor"]["tangential_damping_ratio"] = 0.5;
  j["integration"]["duration_s"] = durationS;
  j["integration"]["frame_interval_s"] = 0.005;
  j["integration"]["time_step_policy"] = "warn";
  return j;
}

// Runs args, killing it with SIGKILL after `ms` unless it ends first. True when killed.
bool runAndKill(const std::vector<std::string>& args, int ms) {
  const pid_t pid = test::startDetached(args);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(ms);
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  kill(pid, SIGKILL);
  waitpid(pid, &status, 0);
  return true;
}

void expectSameRun(const fs::path& a, const fs::path& b) {
  for (const char* f : {"energy.csv", "final_grains.csv", "sandpile.pvd"})
    EXPECT_TRUE(readAll(a / f) == readAll(b / f)) << f << " differs from the uninterrupted run";
  size_t frames = 0;
  for (const auto& e : fs::directory_iterator(a / "frames")) {
    ++frames;
    EXPECT_TRUE(readAll(e.path()) == readAll(b / "frames" / e.path().filename())) << e.path().filename() << " differs";
  }
  size_t framesB = 0;
  for (const auto& e : fs::directory_iterator(b / "frames")) framesB += e.path().extension() == ".vtu" ? 1 : 0;
  EXPECT_EQ(frames, framesB);
  EXPECT_GT(frames, 5u);
}

TEST(RunResume, KilledAtRandomMomentsAndResumedEqualsTheUninterruptedRun) {
  const fs::path root = test::tempDir("sandpile-resume-", "kill");
  fs::create_directories(root);
  const fs::path scene = root / "scene.json";
  std::ofstream(scene) << resumeScene(0.1).dump(2);
  const std::string exe = SANDPILE_EXE;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run("run " + scene.string() + " -o " + (root / "whole").string() + " --quiet --threads 1").code, 0);
  // Kill times are fractions of the uninterrupted run's wall time, so the
  // kills land mid-run on a fast idle machine and on a loaded one alike.
  const int wallMs = int(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  std::printf("[ resume ] uninterrupted run: %d ms\n", wallMs);
  std::mt19937 rng(12);
  int resumedMidRun = 0;
  for (int trial = 0; trial < 3; ++trial) {
    const fs::path dir = root / ("killed" + std::to_string(trial));
    // Kill the first run somewhere in its pour, then kill the resume too
    // (trial 2), then resume to the end.
    bool killed = runAndKill({exe, "run", scene.string(), "-o", dir.string(), "--quiet", "--threads", "1"},
                             std::uniform_int_distribution<int>(wallMs / 4, wallMs * 4 / 5)(rng));
    if (!fs::exists(dir / "checkpoint.bin")) {  // killed before the first checkpoint: start again
      fs::remove_all(dir);
      killed = runAndKill({exe, "run", scene.string(), "-o", dir.string(), "--quiet", "--threads", "1"}, 20 * wallMs + 60000);
    }
    if (killed) ++resumedMidRun;
    if (trial == 2 && killed)
      runAndKill({exe, "run", "--resume", dir.string(), "--quiet", "--threads", "1"},
                 std::uniform_int_distribution<int>(wallMs / 10, wallMs / 3)(rng));
    const test::Result r = test::run("run --resume " + dir.string() + " --quiet --threads 1");
    ASSERT_EQ(r.code, 0) << r.output;
    expectSameRun(root / "whole", dir);
    const json info = json::parse(readAll(dir / "run.json"));
    EXPECT_EQ(info["status"], "finished");
    EXPECT_GE(info["resumes"].size(), 1u);
  }
  EXPECT_GT(resumedMidRun, 0) << "no trial was killed mid-run: the test proved nothing";
  fs::remove_all(root);
}

// SIGTERM, SIGUSR1 (a batch system's warning before preemption) and SIGINT
// stop a run at the next sample boundary with a checkpoint and exit code 4,
// run.json saying so; resumed, it ends with the bytes of the uninterrupted
// run (the stop falls between frames, so this also resumes from a
// checkpoint that is not at a frame).
TEST(RunResume, ASignalCheckpointsAndStopsAndTheResumedRunEqualsTheUninterruptedOne) {
  const fs::path root = test::tempDir("sandpile-resume-", "signal");
  fs::create_directories(root);
  const fs::path scene = root / "scene.json";
  std::ofstream(scene) << resumeScene(0.06).dump(2);
  const std::string exe = SANDPILE_EXE;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(test::run("run " + scene.string() + " -o " + (root / "whole").string() + " --quiet --threads 1").code, 0);
  const int wallMs = int(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  int stopped = 0;
  for (int signal : {SIGTERM, SIGUSR1, SIGINT}) {
    SCOPED_TRACE(signal);
    const fs::path dir = root / ("signal" + std::to_string(signal));
    int status = 0;
    bool signalled = false;
    for (int delayMs = wallMs / 2; !signalled && delayMs > 0; delayMs /= 2) {  // earlier on a faster machine
      fs::remove_all(dir);
      const pid_t pid = test::startDetached({exe, "run", scene.string(), "-o", dir.string(), "--quiet", "--threads", "1"});
      std::this_thread::sleep_for(std::chrono::milliseconds(delayMs));
      signalled = waitpid(pid, &status, WNOHANG) == 0;  // still running
      if (signalled) kill(pid, signal);
      waitpid(pid, &status, 0);
    }
    // not signalled, or signalled before the handlers were in place (the
    // default action), or finished between the check and the signal
    if (!signalled || !WIFEXITED(status) || WEXITSTATUS(status) == 0) continue;
    ASSERT_EQ(WEXITSTATUS(status), 4);
    ++stopped;
    ASSERT_TRUE(fs::exists(dir / "checkpoint.bin"));
    const json info = json::parse(readAll(dir / "run.json"));
    EXPECT_EQ(info["status"], "interrupted");
    EXPECT_EQ(info["interrupted"]["signal"], signal == SIGTERM ? "SIGTERM" : signal == SIGUSR1 ? "SIGUSR1" : "SIGINT");
    EXPECT_TRUE(info["interrupted"]["resumable"].get<bool>());
    EXPECT_LT(info["interrupted"]["time_s"].get<double>(), 0.06);
    const test::Result r = test::run("run --resume " + dir.string() + " --quiet --threads 1");
    ASSERT_EQ(r.code, 0) << r.output;
    expectSameRun(root / "whole", dir);
    EXPECT_EQ(json::parse(readAll(dir / "run.json"))["status"], "finished");
  }
  EXPECT_GE(stopped, 2) << "the signals did not land mid-run: the test proved little";
  fs::remove_all(root);
}

// A run stopped right after each write of a frame in turn (the energy rows,
// the frame's file, the .pvd, the checkpoint), at the start, at the first
// frame and mid-run, also while resuming: resumed, it ends with the bytes of
// the uninterrupted run. A folder stopped before its first checkpoint is
// refused by --resume with a message naming checkpoint.bin (exit 2).
TEST(RunResume, StoppedAtEachWriteBoundaryAndResumedEqualsTheUninterruptedRun) {
  const fs::path root = test::tempDir("sandpile-resume-", "boundary");
  fs::create_directories(root);
  const fs::path scene = root / "scene.json";
  std::ofstream(scene) << resumeScene(0.03).dump(2);  // 7 frames
  ASSERT_EQ(test::run("run " + scene.string() + " -o " + (root / "whole").string() + " --quiet --threads 1").code, 0);
  int resumed = 0, refused = 0;
  for (const char* boundary : {"energy", "frame", "pvd", "checkpoint"})
    for (int nth : {1, 2, 5}) {
      SCOPED_TRACE(std::string(boundary) + ":" + std::to_string(nth));
      const fs::path dir = root / (std::string(boundary) + std::to_string(nth));
      const std::string stop = "SANDPILE_STOP_AFTER_WRITE=" + std::string(boundary) + ":" + std::to_string(nth);
      const test::Result first = test::run("run " + scene.string() + " -o " + dir.string() + " --quiet --threads 1", stop);
      ASSERT_EQ(first.code, 75) << "the run did not stop at the write: " << first.output;
      if (!fs::exists(dir / "checkpoint.bin")) {
        EXPECT_EQ(nth, 1) << "only the start comes before the first checkpoint";
        const test::Result r = test::run("run --resume " + dir.string() + " --quiet --threads 1");
        EXPECT_EQ(r.code, 2) << r.output;
        EXPECT_NE(r.output.find("checkpoint.bin"), std::string::npos) << r.output;
        ++refused;
        continue;
      }
      if (nth == 5 && std::string(boundary) == "energy") {
        // A kill in the middle of the append leaves part of a row.
        std::ofstream(dir / "energy.csv", std::ios::app) << "0.0251,1.2";
      }
      if (nth == 2) {  // stopped again while resuming, a frame later
        const test::Result again = test::run("run --resume " + dir.string() + " --quiet --threads 1", stop);
        ASSERT_EQ(again.code, 75) << again.output;
      }
      const test::Result r = test::run("run --resume " + dir.string() + " --quiet --threads 1");
      ASSERT_EQ(r.code, 0) << r.output;
      expectSameRun(root / "whole", dir);
      ++resumed;
    }
  EXPECT_EQ(refused, 3) << "energy:1, frame:1 and pvd:1 come before the first checkpoint";
  EXPECT_EQ(resumed, 9);
  fs::remove_all(root);
}

// Checkpoints change nothing: frames (and checkpoints) every 1 ms and every
// 100 ms give the same energy.csv and final grains, byte for byte.
TEST(RunResume, TheFrameIntervalDoesNotChangeTheResults) {
  const fs::path root = test::tempDir("sandpile-resume-", "interval");
  fs::create_directories(root);
  json often = resumeScene(0.1), rarely = resumeScene(0.1);
  often["integration"]["frame_interval_s"] = 0.001;
  rarely["integration"]["frame_interval_s"] = 0.1;
  std::ofstream(root / "often.json") << often.dump(2);
  std::ofstream(root / "rarely.json") << rarely.dump(2);
  ASSERT_EQ(test::run("run " + (root / "often.json").string() + " -o " + (root / "often").string() + " --quiet --threads 1").code, 0);
  ASSERT_EQ(test::run("run " + (root / "rarely.json").string() + " -o " + (root / "rarely").string() + " --quiet --threads 2").code, 0);
  for (const char* f : {"energy.csv", "final_grains.csv"})
    EXPECT_TRUE(readAll(root / "often" / f) == readAll(root / "rarely" / f)) << f << " depends on the frame interval";
  EXPECT_EQ(json::parse(readAll(root / "often" / "run.json"))["frames"], 101);
  EXPECT_EQ(json::parse(readAll(root / "rarely" / "run.json"))["frames"], 2);
  EXPECT_EQ(json::parse(readAll(root / "often" / "run.json"))["neighbour_list_builds"],
            json::parse(readAll(root / "rarely" / "run.json"))["neighbour_list_builds"]);
  fs::remove_all(root);
}

// The frames of a run that would fill gigabytes are announced at its start
// (stderr and run.json); a short run says nothing.
TEST(RunFolderBudget, FramesOfSeveralGigabytesAreWarnedOfAtTheStart) {
  const fs::path root = test::tempDir("sandpile-resume-", "budget");
  fs::create_directories(root);
  json scene = resumeScene(0.01);
  scene["integration"]["frame_interval_s"] = 1e-3;
  std::ofstream(root / "scene.json") << scene.dump(2);
  // 1,000 s at 1 ms: a million frames. Stopped after the first checkpoint.
  const test::Result big = test::run("run " + (root / "scene.json").string() + " -o " + (root / "big").string() +
                                         " --duration 1000 --threads 1",
                                     "SANDPILE_STOP_AFTER_WRITE=checkpoint:1");
  EXPECT_EQ(big.code, 75) << big.output;
  EXPECT_NE(big.output.find("the frames of this run will take"), std::string::npos) << big.output;
  EXPECT_NE(big.output.find("frame_interval_s"), std::string::npos) << big.output;
  const test::Result small = test::run("run " + (root / "scene.json").string() + " -o " + (root / "small").string() + " --threads 1");
  EXPECT_EQ(small.code, 0) << small.output;
  EXPECT_EQ(small.output.find("the frames of this run will take"), std::string::npos) << small.output;
  fs::remove_all(root);
}

// The tests run with OMP_WAIT_POLICY=PASSIVE (ctest sets it: the shared
// machine's other jobs), users with sandpile's own short spin
// (GOMP_SPINCOUNT=300, app/main.cpp): the wait changes only how threads
// wait, never the results. Both ways, two threads, byte for byte.
TEST(RunResume, TheOpenMpWaitPolicyDoesNotChangeTheResults) {
  const fs::path root = test::tempDir("sandpile-resume-", "wait");
  fs::create_directories(root);
  std::ofstream(root / "scene.json") << resumeScene(0.03).dump(2);
  const std::string args = "run " + (root / "scene.json").string() + " --quiet --threads 2 -o ";
  ASSERT_EQ(test::run(args + (root / "passive").string(), "OMP_WAIT_POLICY=PASSIVE").code, 0);
  ASSERT_EQ(test::run(args + (root / "spin").string(), "env -u OMP_WAIT_POLICY -u GOMP_SPINCOUNT").code, 0);
  for (const char* f : {"energy.csv", "final_grains.csv"})
    EXPECT_TRUE(readAll(root / "passive" / f) == readAll(root / "spin" / f)) << f << " depends on the wait policy";
  fs::remove_all(root);
}

TEST(RunResume, LongerDurationExtendsAFinishedRunAsIfItHadBeenThatLong) {
  const fs::path root = test::tempDir("sandpile-resume-", "extend");
  fs::create_directories(root);
  const fs::path shortScene = root / "short.json", longScene = root / "long.json";
  std::ofstream(shortScene) << resumeScene(0.03).dump(2);
  std::ofstream(longScene) << resumeScene(0.05).dump(2);
  ASSERT_EQ(test::run("run " + longScene.string() + " -o " + (root / "long").string() + " --quiet --threads 1").code, 0);
  ASSERT_EQ(test::run("run " + shortScene.string() + " -o " + (root / "extended").string() + " --quiet --threads 1").code, 0);
  const test::Result r = test::run("run --resume " + (root / "extended").string() + " --duration 0.05 --quiet --threads 1");
  ASSERT_EQ(r.code, 0) << r.output;
  // The resolved scene of the extended folder still says 0.03 s; the data are those of the 0.05 s run.
  for (const char* f : {"energy.csv", "final_grains.csv", "sandpile.pvd"})
    EXPECT_TRUE(readAll(root / "long" / f) == readAll(root / "extended" / f)) << f;
  fs::remove_all(root);
}

TEST(RunResume, BadUsesExitTwoAndChangeNothing) {
  const fs::path root = test::tempDir("sandpile-resume-", "bad");
  fs::create_directories(root);
  const fs::path scene = root / "scene.json";
  std::ofstream(scene) << resumeScene(0.01).dump(2);
  const fs::path dir = root / "run";
  ASSERT_EQ(test::run("run " + scene.string() + " -o " + dir.string() + " --quiet --threads 1").code, 0);
  const std::string energy = readAll(dir / "energy.csv");
  struct Case {
    std::string args, mentions;
  };
  const std::vector<Case> cases = {
      {"run --resume " + (root / "missing").string(), "scene.json"},
      {"run " + scene.string() + " --resume " + dir.string(), "--resume"},
      {"run --resume " + dir.string() + " --backend gpu", "CPU"},
      {"run --resume " + dir.string() + " --duration 0.005", "past the duration"},
  };
  for (const Case& c : cases) {
    const test::Result r = test::run(c.args);
    EXPECT_EQ(r.code, 2) << c.args << "\n" << r.output;
    EXPECT_NE(r.output.find(c.mentions), std::string::npos) << c.args << "\n" << r.output;
  }
  // A corrupted checkpoint is named, not read.
  {
    std::string bytes = readAll(dir / "checkpoint.bin");
    bytes[bytes.size() / 2] = char(bytes[bytes.size() / 2] ^ 0x20);
    std::ofstream(dir / "checkpoint.bin", std::ios::binary) << bytes;
    const test::Result r = test::run("run --resume " + dir.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("checkpoint.bin"), std::string::npos) << r.output;
  }
  EXPECT_EQ(readAll(dir / "energy.csv"), energy) << "a refused resume must not touch the folder";
  // A folder an older version wrote (energy.csv without the newer columns) is named as such.
  {
    const fs::path older = root / "older";
    ASSERT_EQ(test::run("run " + scene.string() + " -o " + older.string() + " --quiet --threads 1").code, 0);
    std::string text = readAll(older / "energy.csv");
    const std::string newer = ",pile_mass,removed_grains,potential_pile";
    const auto cut = text.find(newer + "\n");
    ASSERT_NE(cut, std::string::npos);
    text.erase(cut, newer.size());
    std::ofstream(older / "energy.csv") << text;
    const test::Result r = test::run("run --resume " + older.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("written by an older sandpile (this version adds the columns " + newer.substr(1) + ")"),
              std::string::npos)
        << r.output;
  }
  // A folder the GPU backend wrote (run.json's backend, no checkpoint.bin) is named as such.
  {
    fs::remove(dir / "checkpoint.bin");
    std::string info = readAll(dir / "run.json");
    const auto at = info.find("\"cpu-double\"");
    ASSERT_NE(at, std::string::npos) << info;
    info.replace(at, std::string("\"cpu-double\"").size(), "\"gpu-float\"");
    std::ofstream(dir / "run.json") << info;
    const test::Result r = test::run("run --resume " + dir.string());
    EXPECT_EQ(r.code, 2) << r.output;
    EXPECT_NE(r.output.find("was run on the GPU backend (gpu-float), which writes no checkpoint.bin"), std::string::npos)
        << r.output;
  }
  fs::remove_all(root);
}

}  // namespace
}  // namespace sp
