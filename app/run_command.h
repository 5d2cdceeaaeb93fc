#pragma once
// `sandpile run` and `sandpile validate`: scene in, run folder out.
#include <optional>
#include <string>

namespace sp {

struct RunOptions {
  std::string scenePath;           // empty: the built-in default scene
  std::string outputDir;           // empty: runs/<scene name>
  std::string backend = "cpu";     // cpu | gpu | auto
  std::string precision = "double";
  std::optional<double> durationS;
  int threads = 0;                 // 0: all cores
  bool force = false;
  bool quiet = false;
  bool frameForces = false;
  bool frameOrientation = false;
  int partitions = 1;              // >1: each frame a .pvtu of N spatial pieces
  bool perGrain = false;           // one point per grain (about 3x smaller frames)
  std::string resumeDir;           // non-empty: go on with this run folder from its last checkpoint
};

/// Exit codes: 0 ok, 2 bad input (nothing written), 3 numerical failure
/// (frames written so far are kept, run.json has the diagnostic), 1 other.
int runRunCommand(const RunOptions& options);
int runValidateCommand(const std::string& scenePath);

}  // namespace sp
