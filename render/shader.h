// GLSL programs from the embedded shaders/ sources, with compile and link logs in the error.
#pragma once

#include <string>
#include <string_view>

#include <glm/mat4x4.hpp>
#include <glm/vec3.hpp>
#include <glm/vec4.hpp>

namespace t2m::render {

class ShaderProgram {
 public:
  // Compiles shaders/<vertex> and shaders/<fragment>; throws t2m::Error with the driver's log.
  ShaderProgram(std::string_view vertex, std::string_view fragment);
  ~ShaderProgram();
  ShaderProgram(const ShaderProgram&) = delete;
  ShaderProgram& operator=(const ShaderProgram&) = delete;

  void use() const;
  unsigned id() const { return program_; }
  // Uniform setters on the program in use; unknown names are ignored (the driver may drop unused ones).
  void set(const char* name, const glm::mat4& m) const;
  void set(const char* name, const glm::vec3& v) const;
  void set(const char* name, const glm::vec4& v) const;
  void set(const char* name, float v) const;

 private:
  unsigned program_ = 0;
};

}  // namespace t2m::render
