#pragma once
// Internal to io/: typed access to one JSON object of a scene file, with the
// key path of every value, type errors and unknown keys collected as issues.
#include <cstdint>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "io/scene_enums.h"
#include "io/scene_json.h"

namespace sp::io::detail {

using Issues = std::vector<SceneIssue>;

/// Shortest text that reads back as the same double.
std::string formatNumber(double v);
/// A JSON value as it would appear in the file, shortened.
std::string describe(const nlohmann::json& v);
std::string joinPath(const std::string& parent, std::string_view key);

template <class E>
using EnumTable = io::EnumTable<E>;

template <class E>
std::string enumChoices(const EnumTable<E>& table) {
  std::string s;
  for (size_t i = 0; i < table.size(); ++i) s += (i ? "|\"" : "\"") + std::string(table[i].first) + "\"";
  return s;
}

class ObjectReader {
 public:
  /// j == nullptr: the object is absent and every key keeps its default.
  ObjectReader(const nlohmann::json* j, std::string path, Issues& issues);
  ObjectReader(const ObjectReader&) = delete;
  ObjectReader& operator=(const ObjectReader&) = delete;

  const std::string& path() const { return path_; }
  std::string sub(std::string_view key) const { return joinPath(path_, key); }
  bool has(std::string_view key) const;
  /// Marks the key as known; nullptr if absent.
  const nlohmann::json* get(std::string_view key);
  void issue(std::string_view key, std::string message) { issues_.push_back({sub(key), std::move(message)}); }

  void number(std::string_view key, double& out);
  void integer(std::string_view key, int& out);
  void unsignedInteger(std::string_view key, std::uint64_t& out);
  void boolean(std::string_view key, bool& out);
  void string(std::string_view key, std::string& out);
  void vec3(std::string_view key, Vec3d& out);
  void vec4(std::string_view key, Vec4d& out);
  template <class E>
  void enumeration(std::string_view key, E& out, const EnumTable<E>& table) {
    const nlohmann::json* v = get(key);
    if (!v) return;
    if (v->is_string()) {
      for (const auto& [name, value] : table)
        if (v->get_ref<const std::string&>() == name) { out = value; return; }
    }
    issue(key, "must be one of " + enumChoices(table) + ", got " + describe(*v));
  }
  /// A nested object: nullptr-backed (defaults) when absent or not an object.
  const nlohmann::json* object(std::string_view key);
  /// Reader of the nested object `key` (guaranteed copy elision).
  ObjectReader child(std::string_view key) { return ObjectReader(object(key), sub(key), issues_); }
  Issues& issues() { return issues_; }

  /// Reports every key that was never asked for (typo protection).
  void finish(const std::vector<std::string_view>& alsoKnown = {});

 private:
  const nlohmann::json* j_;
  std::string path_;
  Issues& issues_;
  std::set<std::string, std::less<>> known_;
};

}  // namespace sp::io::detail
