#pragma once
// Compute shader programs built from named source parts. A kernel's source is
//   #version 430 + defines + shared headers (solver/shared/contact_law.glsl,
//   gpu/shaders/common.glsl) + the kernel body,
// and the line at which each part starts is remembered, so that the driver's
// messages can be mapped back to "<part name>:<line>" whatever was prepended.
// A failure names the kernel, the part and the line.
#include <string>
#include <vector>

namespace sp::gpu {

struct ShaderPart {
  std::string name;  // e.g. "solver/shared/contact_law.glsl"
  std::string text;
};

class ShaderProgram {
 public:
  ShaderProgram() = default;
  ~ShaderProgram();
  ShaderProgram(ShaderProgram&& o) noexcept;
  ShaderProgram& operator=(ShaderProgram&& o) noexcept;
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  /// Compiles and links one compute shader. `preamble` goes right after
  /// #version (defines, no line mapping needed); `parts` follow in order.
  /// On failure returns false and sets error to
  ///   "compute shader '<kernel>' failed to compile:\n<part>:<line>(<col>): error: ..."
  bool build(const std::string& kernelName, const std::string& preamble, const std::vector<ShaderPart>& parts,
             std::string& error);

  unsigned id() const { return program_; }
  const std::string& name() const { return name_; }
  /// Location of a uniform (-1 when the compiler removed or never had it).
  int uniform(const char* uniformName) const;

  /// Rewrites a driver log's "0:L(C)" (Mesa) or "0(L)" (NVIDIA) locations,
  /// L a line of the assembled text, into "<part name>:<line in part>(C)".
  /// firstLines[i] is the assembled line on which parts[i] starts.
  static std::string mapLog(const std::string& log, const std::vector<ShaderPart>& parts, const std::vector<int>& firstLines);

 private:
  unsigned program_ = 0;
  std::string name_;
};

}  // namespace sp::gpu
