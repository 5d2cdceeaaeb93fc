#include "io/json_text.h"

#include <algorithm>
#include <exception>
#include <new>
#include <utility>
#include <vector>

#include "io/scene_reader.h"

namespace sp::io {

using nlohmann::json;

namespace {

// A SAX handler that builds the document with nlohmann's own DOM builder and
// keeps the key path of the value being read, so that an error can name it.
class PathTrackingSax {
 public:
  using number_integer_t = json::number_integer_t;
  using number_unsigned_t = json::number_unsigned_t;
  using number_float_t = json::number_float_t;
  using string_t = json::string_t;
  using binary_t = json::binary_t;

  explicit PathTrackingSax(json& out) : dom_(out, false) {}

  bool null() { return value() && dom_.null(); }
  bool boolean(bool v) { return value() && dom_.boolean(v); }
  bool number_integer(number_integer_t v) { return value() && dom_.number_integer(v); }
  bool number_unsigned(number_unsigned_t v) { return value() && dom_.number_unsigned(v); }
  bool number_float(number_float_t v, const string_t& s) { return value() && dom_.number_float(v, s); }
  bool string(string_t& v) { return value() && dom_.string(v); }
  bool binary(binary_t& v) { return value() && dom_.binary(v); }
  bool start_object(std::size_t n) { return open(false) && dom_.start_object(n); }
  bool key(string_t& k) {
    frames_.back().key = k;
    frames_.back().hasKey = true;
    return dom_.key(k);
  }
  bool end_object() {
    frames_.pop_back();
    return dom_.end_object();
  }
  bool start_array(std::size_t n) { return open(true) && dom_.start_array(n); }
  bool end_array() {
    frames_.pop_back();
    return dom_.end_array();
  }
  bool parse_error(std::size_t byte, const std::string& token, const nlohmann::detail::exception& e) {
    errorByte = byte;
    errorToken = token;
    errorId = e.id;
    errorWhat = e.what();
    errorPath = path(true);
    return false;
  }

  /// The key path of the current value; `pending`: of the array element not yet counted (the one that failed).
  std::string path(bool pending) const {
    std::string p;
    for (const Frame& f : frames_) {
      if (f.array) {
        const std::size_t i = pending && &f == &frames_.back() ? f.count : (f.count > 0 ? f.count - 1 : 0);
        p += '[';  // piecewise: GCC 12 warns falsely (-Wrestrict) on "[" + std::to_string(i)
        p += std::to_string(i);
        p += ']';
      } else if (f.hasKey) {
        p = detail::joinPath(p, f.key);
      }
    }
    return p;
  }

  bool tooDeep = false;
  std::size_t errorByte = 0;
  int errorId = 0;
  std::string errorToken, errorWhat, errorPath;

 private:
  struct Frame {
    bool array = false;
    bool hasKey = false;
    std::string key;
    std::size_t count = 0;  // array elements begun so far
  };
  bool value() {
    if (!frames_.empty() && frames_.back().array) ++frames_.back().count;
    return true;
  }
  bool open(bool array) {
    value();
    if (frames_.size() >= kMaxJsonDepth) {
      tooDeep = true;
      errorPath = path(false);
      return false;
    }
    frames_.push_back({array, false, {}, 0});
    return true;
  }

  nlohmann::detail::json_sax_dom_parser<json> dom_;
  std::vector<Frame> frames_;
};

// At most n bytes of s (cut on a UTF-8 character boundary), "..." when cut.
std::string shortened(const std::string& s, std::size_t n) {
  if (s.size() <= n) return s;
  while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
  return s.substr(0, n) + "...";
}

}  // namespace

std::string textPosition(const std::string& text, std::size_t byte, const std::string& sourceName) {
  std::size_t line = 1, column = 1;
  const std::size_t end = std::min<std::size_t>(byte > 0 ? byte - 1 : 0, text.size());
  for (std::size_t i = 0; i < end; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return sourceName + ":" + std::to_string(line) + ":" + std::to_string(column);
}

std::optional<SceneIssue> parseJsonText(const std::string& text, const std::string& sourceName, json& out) {
  out = json();
  try {
    PathTrackingSax sax(out);
    if (json::sax_parse(text, &sax)) return std::nullopt;
    out = json();
    const std::string where = textPosition(text, sax.errorByte, sourceName);
    const std::string at = where.substr(sourceName.size() + 1);  // "LINE:COLUMN"
    const std::string line = at.substr(0, at.find(':')), column = at.substr(at.find(':') + 1);
    if (sax.tooDeep) {
      std::string path = sax.errorPath;
      if (path.size() > 60) path = path.substr(0, path.find('[', 40)) + "[...]";
      return SceneIssue{path.empty() ? sourceName : path,
                        "nesting deeper than " + std::to_string(kMaxJsonDepth) + " levels of objects and arrays (" +
                            sourceName + ")"};
    }
    if (sax.errorId == 406) {  // out_of_range: number overflow; name where the number starts
      const std::string start = textPosition(text, sax.errorByte + 1 - std::min(sax.errorByte, sax.errorToken.size()), sourceName);
      return SceneIssue{sax.errorPath.empty() ? start : sax.errorPath,
                        "the number " + shortened(sax.errorToken, 40) +
                            " is out of the range of a double (magnitude at most 1.8e308), at " + start};
    }
    std::string what = sax.errorWhat;
    const auto pos = what.find("parse error");
    if (pos != std::string::npos) what = what.substr(pos);
    what = shortened(what, 300);  // the library quotes the whole token read, e.g. an unterminated string
    const std::string in = sax.errorPath.empty() ? "" : " (in " + sax.errorPath + ")";
    return SceneIssue{where, "JSON syntax error at line " + line + ", column " + column + in + ": " + what};
  } catch (const std::bad_alloc&) {
    out = json();
    return SceneIssue{sourceName, "out of memory while reading the JSON text (" + std::to_string(text.size()) + " bytes)"};
  } catch (const std::exception& e) {
    out = json();
    return SceneIssue{sourceName, std::string("cannot read the JSON text: ") + e.what()};
  }
}

}  // namespace sp::io
