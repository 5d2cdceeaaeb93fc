#pragma once
// `sandpile analyze DIR [--periods N | --period-times t1,t2,...]`: reads the
// run folder, runs every analysis of design.md section 4, writes
// DIR/analysis/report.json, report.md and the PNG figures
// (docs/analysis-report.md), and, when the folder has frames
// (sandpile.pvd), the flank check of the detected avalanches against them.
// app/main.cpp wires this into the CLI.
#include <string>
#include <vector>

#include "analysis/flank_check.h"

namespace sp {

struct AnalyzeOptions {
  std::string runDir;
  int periods = 4;                  // equal parts of the pour
  std::vector<double> periodTimes;  // boundary times (s); >= 2 override `periods`
  bool quiet = false;               // no progress lines on stdout (errors still go to stderr)
  bool flankCheck = true;           // compare the avalanches with the frames when sandpile.pvd exists
  analysis::FlankOptions flank;     // its thresholds (the defaults are docs/analysis-report.md's)
};

// Exit codes: 0 ok (some analyses may be skipped; the report says which),
// 2 bad input (missing folder, missing or malformed energy.csv: the message
// names the file, line and column; the report is still written with what
// could be done), 1 anything else (e.g. the output cannot be written).
int runAnalyzeCommand(const AnalyzeOptions& options);

// `sandpile analyze DIR DIR ... [--pooled OUT]`: analyses each folder as
// above, then pools their mass-loss events (analysis/pooled_events.h) into
// OUT/pooled.json and OUT/pooled.md. Exit 2 when a folder is missing or its
// analysis has no mass-loss section (not a plate run); the worst exit code
// of the single analyses otherwise.
int runPooledAnalyzeCommand(const AnalyzeOptions& options, const std::vector<std::string>& dirs, const std::string& pooledDir);

}  // namespace sp
