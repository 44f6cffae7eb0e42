#include "render/shader.h"

#include <algorithm>
#include <string>
#include <vector>

#include <glm/gtc/type_ptr.hpp>

#include "render/gl.h"
#include "render/shader_sources.h"
#include "skeleton/error.h"

namespace t2m::render {
namespace {

std::string shader_log(GLuint shader) {
  GLint length = 0;
  glGetShaderiv(shader, GL_INFO_LOG_LENGTH, &length);
  std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
  glGetShaderInfoLog(shader, length, nullptr, log.data());
  return log.c_str();
}

GLuint compile(GLenum type, std::string_view name) {
  const std::string_view source = shader_source(name);
  GLuint shader = glCreateShader(type);
  const char* text = source.data();
  const GLint length = static_cast<GLint>(source.size());
  glShaderSource(shader, 1, &text, &length);
  glCompileShader(shader);
  GLint ok = 0;
  glGetShaderiv(shader, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    const std::string log = shader_log(shader);
    glDeleteShader(shader);
    fail("shaders/" + std::string(name), "compile", log);
  }
  return shader;
}

}  // namespace

std::string_view shader_source(std::string_view name) {
  for (const auto& s : embedded_shaders())
    if (s.name == name) return s.source;
  fail("shaders/" + std::string(name), "", "no such embedded shader");
}

ShaderProgram::ShaderProgram(std::string_view vertex, std::string_view fragment) {
  const GLuint vs = compile(GL_VERTEX_SHADER, vertex);
  GLuint fs = 0;
  try {
    fs = compile(GL_FRAGMENT_SHADER, fragment);
  } catch (...) {
    glDeleteShader(vs);
    throw;
  }
  program_ = glCreateProgram();
  glAttachShader(program_, vs);
  glAttachShader(program_, fs);
  glLinkProgram(program_);
  glDeleteShader(vs);
  glDeleteShader(fs);
  GLint ok = 0;
  glGetProgramiv(program_, GL_LINK_STATUS, &ok);
  if (!ok) {
    GLint length = 0;
    glGetProgramiv(program_, GL_INFO_LOG_LENGTH, &length);
    std::string log(static_cast<std::size_t>(std::max(length, 1)), '\0');
    glGetProgramInfoLog(program_, length, nullptr, log.data());
    glDeleteProgram(program_);
    program_ = 0;
    fail("shaders/" + std::string(vertex) + " + " + std::string(fragment), "link", log.c_str());
  }
}

ShaderProgram::~ShaderProgram() {
  if (program_) glDeleteProgram(program_);
}

void ShaderProgram::use() const { glUseProgram(program_); }

void ShaderProgram::set(const char* name, const glm::mat4& m) const {
  glUniformMatrix4fv(glGetUniformLocation(program_, name), 1, GL_FALSE, glm::value_ptr(m));
}
void ShaderProgram::set(const char* name, const glm::vec3& v) const {
  glUniform3fv(glGetUniformLocation(program_, name), 1, glm::value_ptr(v));
}
void ShaderProgram::set(const char* name, const glm::vec4& v) const {
  glUniform4fv(glGetUniformLocation(program_, name), 1, glm::value_ptr(v));
}
void ShaderProgram::set(const char* name, float v) const { glUniform1f(glGetUniformLocation(program_, name), v); }

}  // namespace t2m::render
