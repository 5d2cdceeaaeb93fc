#pragma once
// Checks that every file of a run folder parses (mutated and killed
// runs): scene.json validates, run.json is JSON with only finite numbers,
// energy.csv has whole rows of finite numbers, final_grains.csv parses, the
// .pvd lists only frames that VTK reads completely with finite values, and
// no frame on disk is listed twice. Returns the problems, one per entry.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <vtkUnstructuredGrid.h>

#include "analysis/run_folder.h"
#include "io/json_text.h"
#include "io/run_reader.h"
#include "io/scene_json.h"

namespace sp::test {

inline std::string readAll(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Every number of j finite, no null (nlohmann writes NaN and inf as null).
inline void finiteJson(const nlohmann::json& j, const std::string& at, std::vector<std::string>& problems) {
  if (j.is_null()) problems.push_back(at + ": null (a NaN or inf was written)");
  else if (j.is_number_float() && !std::isfinite(j.get<double>())) problems.push_back(at + ": not finite");
  else if (j.is_object())
    for (const auto& [k, v] : j.items()) finiteJson(v, at + "." + k, problems);
  else if (j.is_array())
    for (size_t i = 0; i < j.size(); ++i) finiteJson(j[i], at + "[" + std::to_string(i) + "]", problems);
}

struct FolderCheck {
  std::vector<std::string> problems;
  size_t energyRows = 0;
  size_t frames = 0;
  bool hasRunJson = false;
  std::string status;  // run.json "status"
};

inline FolderCheck checkRunFolder(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  FolderCheck c;
  auto& problems = c.problems;
  std::error_code ec;
  if (fs::exists(dir / "scene.json", ec)) {
    const io::SceneParse p = io::parseSceneFile((dir / "scene.json").string());
    if (!p.ok()) problems.push_back("scene.json does not validate: " + io::formatIssues(p.issues));
  }
  if (fs::exists(dir / "run.json", ec)) {
    c.hasRunJson = true;
    nlohmann::json j;
    if (auto bad = io::parseJsonText(readAll(dir / "run.json"), "run.json", j)) {
      problems.push_back(io::formatIssue(*bad));
    } else {
      finiteJson(j, "run.json", problems);
      if (j.contains("status") && j["status"].is_string()) c.status = j["status"];
      else problems.push_back("run.json has no status");
    }
  }
  if (fs::exists(dir / "energy.csv", ec)) {
    try {
      c.energyRows = analysis::readEnergyCsv(dir).size();
    } catch (const std::exception& e) {
      problems.push_back(e.what());
    }
  }
  if (fs::exists(dir / "final_grains.csv", ec)) {
    try {
      (void)analysis::parseFinalGrainsCsv(analysis::readTextFile(dir / "final_grains.csv"), "final_grains.csv");
    } catch (const std::exception& e) {
      problems.push_back(e.what());
    }
  }
  if (fs::exists(dir / "sandpile.pvd", ec)) {
    std::vector<io::PvdFrame> frames;
    std::string error;
    if (!io::readPvd((dir / "sandpile.pvd").string(), frames, error)) problems.push_back(error);
    std::set<std::string> seen;
    for (const io::PvdFrame& f : frames) {
      if (!seen.insert(f.file).second) problems.push_back("sandpile.pvd lists " + f.file + " twice");
      if (f.file.size() > 4 && f.file.substr(f.file.size() - 4) == ".vtu" && !io::readVtuFrame((dir / f.file).string(), error))
        problems.push_back(error);
    }
    c.frames = frames.size();
  }
  return c;
}

}  // namespace sp::test
