#include "gpu/shader_program.h"

#include <epoxy/gl.h>

#include <algorithm>
#include <regex>
#include <utility>

namespace sp::gpu {

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

ShaderProgram::ShaderProgram(ShaderProgram&& o) noexcept
    : program_(std::exchange(o.program_, 0u)), name_(std::move(o.name_)) {}

ShaderProgram& ShaderProgram::operator=(ShaderProgram&& o) noexcept {
  if (this != &o) {
    if (program_) glDeleteProgram(program_);
    program_ = std::exchange(o.program_, 0u);
    name_ = std::move(o.name_);
  }
  return *this;
}

int ShaderProgram::uniform(const char* uniformName) const { return glGetUniformLocation(program_, uniformName); }

std::string ShaderProgram::mapLog(const std::string& log, const std::vector<ShaderPart>& parts,
                                  const std::vector<int>& firstLines) {
  // Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C1008: ...". The line
  // counts from the #version line of the whole text (no #line directives are
  // used: Mesa ignores their source-string number).
  static const std::regex location(R"((^|\n)\s*(\d+)(?::(\d+)\((\d+)\)|\((\d+)\)))");
  std::string out;
  size_t last = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), location); it != std::sregex_iterator(); ++it) {
    const std::smatch& m = *it;
    out.append(log, last, size_t(m.position(0)) - last);
    const int line = std::stoi(m[3].matched ? m[3].str() : m[5].str());
    std::string where = "line " + std::to_string(line) + " of the assembled source (preamble)";
    for (size_t p = parts.size(); p-- > 0;) {
      if (line >= firstLines[p]) {
        where = parts[p].name + ":" + std::to_string(line - firstLines[p] + 1);
        break;
      }
    }
    out += m[1].str();
    out += where;
    if (m[4].matched) {
      out += '(';
      out += m[4].str();
      out += ')';
    }
    last = size_t(m.position(0) + m.length(0));
  }
  out.append(log, last, std::string::npos);
  return out;
}

bool ShaderProgram::build(const std::string& kernelName, const std::string& preamble, const std::vector<ShaderPart>& parts,
                          std::string& error) {
  name_ = kernelName;
  std::string source = "#version 430 core\n" + preamble;
  if (source.back() != '\n') source += '\n';
  std::vector<int> firstLines;
  for (const ShaderPart& part : parts) {
    firstLines.push_back(int(std::count(source.begin(), source.end(), '\n')) + 1);
    source += part.text;
    if (source.back() != '\n') source += '\n';
  }
  const GLuint shader = glCreateShader(GL_COMPUTE_SHADER);
  if (!shader) {
    error = "compute shader '" + kernelName + "': glCreateShader failed (GL error " + std::to_string(glGetError()) + ")";
    return false;
  }
  const char* text = source.c_str();
  glShaderSource(shader, 1, &text, nullptr);
  glCompileShader(shader);
  GLint ok = GL_FALSE;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
    std::string log(size_t(std::max(length, 1)), '\0');
    glGetShaderInfoLog(shader, length, nullptr, log.data());
    log.resize(log.find('\0') == std::string::npos ? log.size() : log.find('\0'));
    glDeleteShader(shader);
    error = "compute shader '" + kernelName + "' failed to compile:\n" + mapLog(log, parts, firstLines);
    return false;
  }
  const GLuint program = glCreateProgram();
  glAttachShader(program, shader);
  glLinkProgram(program);
  glDeleteShader(shader);
  glGetProgramiv(program, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetProgramiv(program, GL_INFO_LOG_LENGTH, &length);
    std::string log(size_t(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program, length, nullptr, log.data());
    log.resize(log.find('\0') == std::string::npos ? log.size() : log.find('\0'));
    glDeleteProgram(program);
    error = "compute shader '" + kernelName + "' failed to link:\n" + mapLog(log, parts, firstLines);
    return false;
  }
  if (program_) glDeleteProgram(program_);
  program_ = program;
  return true;
}

}  // namespace sp::gpu
