// OpenGL helpers of the renderer (renderer.hpp): a linked shader program that sets its uniforms
// by name, and a float vertex attribute. Needs a current OpenGL context.
#pragma once

#include <stdexcept>
#include <string>
#include <utility>

#include <epoxy/gl.h>
#include <fmt/format.h>
#include <Eigen/Core>

#include "osimskin/render/renderer.hpp"

namespace osimskin::render::detail {

// Compiles one shader; std::runtime_error with the driver's log if it does not compile.
GLuint compile(GLenum type, const std::string& source, const char* name);

class Program {
 public:
  Program() = default;
  Program(const std::string& vertex, const std::string& fragment, const char* name) {
    const GLuint vs = compile(GL_VERTEX_SHADER, vertex, name);
    const GLuint fs = compile(GL_FRAGMENT_SHADER, fragment, name);
    id_ = glCreateProgram();
    glAttachShader(id_, vs);
    glAttachShader(id_, fs);
    glLinkProgram(id_);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint ok = 0;
    glGetProgramiv(id_, GL_LINK_STATUS, &ok);
    if (!ok) {
      char log[4096];
      glGetProgramInfoLog(id_, sizeof log, nullptr, log);
      throw std::runtime_error(fmt::format("renderer: the {} program does not link: {}", name, log));
    }
  }
  Program(Program&& o) noexcept : id_(std::exchange(o.id_, 0)) {}
  Program& operator=(Program&& o) noexcept {
    std::swap(id_, o.id_);
    return *this;
  }
  ~Program() {
    if (id_ != 0) glDeleteProgram(id_);
  }
  void use() const { glUseProgram(id_); }
  GLint at(const char* name) const { return glGetUniformLocation(id_, name); }
  void set(const char* name, int v) const { glUniform1i(at(name), v); }
  void set(const char* name, float v) const { glUniform1f(at(name), v); }
  void set(const char* name, const Eigen::Vector2f& v) const { glUniform2fv(at(name), 1, v.data()); }
  void set(const char* name, const Eigen::Vector3f& v) const { glUniform3fv(at(name), 1, v.data()); }
  void set(const char* name, const Eigen::Vector4f& v) const { glUniform4fv(at(name), 1, v.data()); }
  void set(const char* name, const Rgb& v) const { glUniform3fv(at(name), 1, v.data()); }
  void set(const char* name, const Eigen::Matrix4f& m) const { glUniformMatrix4fv(at(name), 1, GL_FALSE, m.data()); }
  void set(const char* name, const Eigen::Matrix3f& m) const { glUniformMatrix3fv(at(name), 1, GL_FALSE, m.data()); }

 private:
  GLuint id_ = 0;
};

// Binds `buffer` as the float attribute `location` of `size` components of the bound vertex array.
void attribute(GLuint buffer, GLuint location, GLint size);

}  // namespace osimskin::render::detail
