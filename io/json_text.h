#pragma once
// JSON text in, nlohmann::json out, with every way the text can be bad turned
// into one issue instead of an exception: syntax errors (path
// "FILE:LINE:COLUMN"), numbers that overflow a double (path: the key path of
// the value, e.g. "gravity_mps2[2]") and nesting deeper than kMaxJsonDepth.
// The scene parser and the run-folder readers use it (docs/bad-input.md).
#include <cstddef>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "io/scene_json.h"

namespace sp::io {

/// Deeper than any scene or run file needs; deeper text is refused before it can exhaust the stack.
constexpr std::size_t kMaxJsonDepth = 64;

/// Parses `text` into `out`. Returns nullopt on success, else the one issue
/// that stopped the parse (out is then null). Never throws.
std::optional<SceneIssue> parseJsonText(const std::string& text, const std::string& sourceName, nlohmann::json& out);

/// "FILE:LINE:COLUMN" of the byte offset `byte` (1-based, just past the offending character) in text.
std::string textPosition(const std::string& text, std::size_t byte, const std::string& sourceName);

}  // namespace sp::io
