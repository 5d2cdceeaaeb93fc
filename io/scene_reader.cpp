#include "io/scene_reader.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cctype>
#include <cmath>
#include <limits>

namespace sp::io::detail {

using nlohmann::json;

std::string formatNumber(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  std::array<char, 64> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

std::string describe(const json& v) {
  std::string text;
  if (v.is_number_float()) text = formatNumber(v.get<double>());
  else text = v.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);  // never throws on bad UTF-8
  if (text.size() > 60) {
    size_t cut = 57;
    while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut;  // not inside a UTF-8 sequence
    text = text.substr(0, cut) + "...";
  }
  if (v.is_number() || v.is_boolean() || v.is_null()) return text;
  return std::string(v.type_name()) + " " + text;
}

std::string joinPath(const std::string& parent, std::string_view key) {
  // A key that is empty or not a plain name is shown as a JSON string, so that the path stays readable.
  const bool plain = !key.empty() && std::all_of(key.begin(), key.end(), [](char ch) {
    return std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-';
  });
  const std::string k = plain ? std::string(key) : json(std::string(key)).dump(-1, ' ', true, json::error_handler_t::replace);
  if (parent.empty()) return k;
  return parent + "." + k;
}

static size_t editDistance(std::string_view a, std::string_view b) {
  std::vector<size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

ObjectReader::ObjectReader(const json* j, std::string path, Issues& issues)
    : j_(j), path_(std::move(path)), issues_(issues) {}

bool ObjectReader::has(std::string_view key) const { return j_ && j_->contains(key); }

const json* ObjectReader::get(std::string_view key) {
  known_.emplace(key);
  if (!j_) return nullptr;
  const auto it = j_->find(key);
  return it == j_->end() ? nullptr : &*it;
}

void ObjectReader::number(std::string_view key, double& out) {
  const json* v = get(key);
  if (!v) return;
  if (!v->is_number()) { issue(key, "must be a number, got " + describe(*v)); return; }
  const double d = v->get<double>();
  if (!std::isfinite(d)) { issue(key, "must be a finite number, got " + formatNumber(d)); return; }
  out = d;
}

static bool integralValue(const json& v, long double& out) {
  if (v.is_number_unsigned()) { out = static_cast<long double>(v.get<std::uint64_t>()); return true; }
  if (v.is_number_integer()) { out = static_cast<long double>(v.get<std::int64_t>()); return true; }
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && std::floor(d) == d) { out = d; return true; }
  }
  return false;
}

void ObjectReader::integer(std::string_view key, int& out) {
  const json* v = get(key);
  if (!v) return;
  long double x = 0;
  if (!integralValue(*v, x) || x < std::numeric_limits<int>::min() || x > std::numeric_limits<int>::max()) {
    issue(key, "must be an integer, got " + describe(*v));
    return;
  }
  out = static_cast<int>(x);
}

void ObjectReader::unsignedInteger(std::string_view key, std::uint64_t& out) {
  const json* v = get(key);
  if (!v) return;
  if (v->is_number_unsigned()) { out = v->get<std::uint64_t>(); return; }
  long double x = 0;
  if (!integralValue(*v, x) || x < 0 || x > 1.8e19L) {
    issue(key, "must be an integer >= 0, got " + describe(*v));
    return;
  }
  out = static_cast<std::uint64_t>(x);
}

void ObjectReader::boolean(std::string_view key, bool& out) {
  const json* v = get(key);
  if (!v) return;
  if (!v->is_boolean()) { issue(key, "must be true or false, got " + describe(*v)); return; }
  out = v->get<bool>();
}

void ObjectReader::string(std::string_view key, std::string& out) {
  const json* v = get(key);
  if (!v) return;
  if (!v->is_string()) { issue(key, "must be a string, got " + describe(*v)); return; }
  out = v->get<std::string>();
}

template <size_t N>
static bool readArray(const json& v, std::array<double, N>& out) {
  if (!v.is_array() || v.size() != N) return false;
  for (size_t i = 0; i < N; ++i) {
    if (!v[i].is_number()) return false;
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i])) return false;
  }
  return true;
}

void ObjectReader::vec3(std::string_view key, Vec3d& out) {
  const json* v = get(key);
  if (!v) return;
  std::array<double, 3> a{};
  if (!readArray(*v, a)) { issue(key, "must be an array of 3 finite numbers [x, y, z], got " + describe(*v)); return; }
  out = {a[0], a[1], a[2]};
}

void ObjectReader::vec4(std::string_view key, Vec4d& out) {
  const json* v = get(key);
  if (!v) return;
  std::array<double, 4> a{};
  if (!readArray(*v, a)) { issue(key, "must be an array of 4 finite numbers [x, y, z, w], got " + describe(*v)); return; }
  out = {a[0], a[1], a[2], a[3]};
}

const json* ObjectReader::object(std::string_view key) {
  const json* v = get(key);
  if (!v) return nullptr;
  if (!v->is_object()) { issue(key, "must be an object {...}, got " + describe(*v)); return nullptr; }
  return v;
}

void ObjectReader::finish(const std::vector<std::string_view>& alsoKnown) {
  for (std::string_view k : alsoKnown) known_.emplace(k);
  if (!j_) return;
  for (const auto& [key, value] : j_->items()) {
    if (known_.count(key)) continue;
    // Suggest the closest known key: a few edits away, or the key without its unit suffix.
    std::string best;
    size_t bestDistance = std::max<size_t>(3, key.size() / 3) + 1;
    for (const std::string& k : known_) {
      const bool prefix = key.size() >= 4 && (k.rfind(key, 0) == 0 || key.rfind(k, 0) == 0);
      const size_t d = prefix ? 1 : editDistance(key, k);
      if (d < bestDistance) { bestDistance = d; best = k; }
    }
    std::string message = "unknown key";
    if (!best.empty()) message += " (did you mean \"" + best + "\"?)";
    else {
      message += "; allowed keys: ";
      bool first = true;
      for (const std::string& k : known_) { message += (first ? "" : ", ") + k; first = false; }
    }
    issues_.push_back({sub(key), message});
  }
}

}  // namespace sp::io::detail
