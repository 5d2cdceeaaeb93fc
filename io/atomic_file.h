#pragma once
// Atomic file replacement: the bytes go to a temporary file in the target's
// folder, are flushed to disk, and the temporary is renamed over the target,
// so a reader sees either the old file or the complete new one, never a part.
#include <string>
#include <string_view>

namespace sp::io {

/// Writes `bytes` to `path` atomically. Returns false and sets `error` (naming
/// the path and the reason) on failure; the target is then left untouched and
/// no temporary file is left behind.
bool writeFileAtomically(const std::string& path, std::string_view bytes, std::string& error);

/// As above; throws std::runtime_error with the message on failure.
void writeFileAtomically(const std::string& path, std::string_view bytes);

/// A temporary name next to `path` (same folder, so rename is atomic), unique
/// per process and call: "<dir>/.<name>.tmp.<pid>.<n>".
std::string temporaryPathFor(const std::string& path);

/// Renames `from` over `to` atomically; on failure removes `from` and returns false.
bool commitTemporary(const std::string& from, const std::string& to, std::string& error);

}  // namespace sp::io
