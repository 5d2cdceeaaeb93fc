#include "analysis/run_folder.h"

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <unistd.h>

namespace sp::analysis {

namespace fs = std::filesystem;

std::string readTextFile(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path.string(), 0, 0, "file does not exist");
  if (fs::is_directory(path, ec)) throw InputError(path.string(), 0, 0, "is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, 0, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

EnergySeries readEnergyCsv(const fs::path& runDir) {
  const fs::path p = runDir / "energy.csv";
  return parseEnergyCsv(readTextFile(p), p.string());
}

GrainPositions parseFinalGrainsCsv(std::string_view text, const std::string& source) {
  GrainPositions g;
  std::size_t pos = 0, lineNo = 0;
  int ix = -1, iy = -1, iz = -1, ir = -1;
  std::size_t nFields = 0;
  bool header = false;
  while (pos < text.size()) {
    std::size_t nl = text.find('\n', pos);
    if (nl == std::string_view::npos) nl = text.size();
    std::string_view line = text.substr(pos, nl - pos);
    pos = nl + 1;
    ++lineNo;
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.remove_suffix(1);
    if (line.empty() || line.front() == '#') continue;
    std::vector<std::string_view> f;
    for (std::size_t s = 0;;) {
      const std::size_t c = line.find(',', s);
      std::string_view field = line.substr(s, c == std::string_view::npos ? std::string_view::npos : c - s);
      while (!field.empty() && field.front() == ' ') field.remove_prefix(1);
      while (!field.empty() && field.back() == ' ') field.remove_suffix(1);
      f.push_back(field);
      if (c == std::string_view::npos) break;
      s = c + 1;
    }
    if (!header) {
      for (std::size_t c = 0; c < f.size(); ++c) {
        if (f[c] == "x") ix = static_cast<int>(c);
        if (f[c] == "y") iy = static_cast<int>(c);
        if (f[c] == "z") iz = static_cast<int>(c);
        if (f[c] == "region") ir = static_cast<int>(c);
      }
      if (ix < 0 || iy < 0 || iz < 0) throw InputError(source, lineNo, 0, "header lacks one of the columns x, y, z");
      nFields = f.size();
      header = true;
      continue;
    }
    if (f.size() != nFields)
      throw InputError(source, lineNo, std::min(f.size(), nFields) + 1,
                       "row has " + std::to_string(f.size()) + " fields, header has " + std::to_string(nFields));
    auto value = [&](int c) {
      double v = 0;
      const std::string_view s = f[static_cast<std::size_t>(c)];
      const auto res = std::from_chars(s.data(), s.data() + s.size(), v);
      if (res.ec != std::errc() || res.ptr != s.data() + s.size() || !std::isfinite(v))
        throw InputError(source, lineNo, static_cast<std::size_t>(c) + 1, "'" + std::string(s) + "' is not a finite number");
      return v;
    };
    g.x.push_back(value(ix));
    g.y.push_back(value(iy));
    g.z.push_back(value(iz));
    if (ir >= 0) g.region.push_back(static_cast<int>(std::lround(value(ir))));
  }
  if (!header) throw InputError(source, 0, 0, "file is empty (no header line)");
  return g;
}

std::optional<GrainPositions> readFinalGrains(const fs::path& runDir, std::string& message) {
  const fs::path p = runDir / "final_grains.csv";
  std::error_code ec;
  if (!fs::exists(p, ec)) {
    message = p.string() + " not found; the angle of repose needs the final grain positions";
    return std::nullopt;
  }
  try {
    return parseFinalGrainsCsv(readTextFile(p), p.string());
  } catch (const std::exception& e) {
    message = e.what();
    return std::nullopt;
  }
}

void writeFileAtomic(const fs::path& path, std::string_view bytes) {
  static std::atomic<unsigned> counter{0};
  const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::string name(".");  // appended piecewise: GCC 12 warns falsely (-Wrestrict) on "." + std::string
  name += path.filename().string();
  name += ".tmp-";
  name += std::to_string(::getpid());
  name += "-";
  name += std::to_string(counter++);
  const fs::path tmp = dir / name;
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot create " + tmp.string() + ": " + std::strerror(errno));
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.flush();
    if (!out) {
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot write " + tmp.string());
    }
  }
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw std::runtime_error("cannot rename " + tmp.string() + " to " + path.string() + ": " + ec.message());
  }
}

fs::path ensureAnalysisDir(const fs::path& runDir) {
  const fs::path d = runDir / "analysis";
  std::error_code ec;
  fs::create_directories(d, ec);
  if (ec) throw std::runtime_error("cannot create " + d.string() + ": " + ec.message());
  return d;
}

}  // namespace sp::analysis
