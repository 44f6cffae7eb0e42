#include "render/context.h"

#include <string>

#include "render/gl.h"
#include "skeleton/error.h"

namespace t2m::render {
namespace {

const char* gl_error_name(GLenum e) {
  switch (e) {
    case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
    case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
    case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
    case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
    case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
    default: return "unknown GL error";
  }
}

}  // namespace

std::string GlContext::gl_description() const {
  const auto* version = reinterpret_cast<const char*>(glGetString(GL_VERSION));
  const auto* renderer = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  return std::string("OpenGL ") + (version ? version : "?") + " (" + (renderer ? renderer : "?") + ")";
}

bool is_software_renderer() {
  const auto* r = reinterpret_cast<const char*>(glGetString(GL_RENDERER));
  if (!r) return false;
  const std::string name(r);
  for (const char* cpu : {"llvmpipe", "softpipe", "swrast", "Software Rasterizer"})
    if (name.find(cpu) != std::string::npos) return true;
  return false;
}

void load_gl(GlProcLoader loader, const std::string& backend) {
  const int version = gladLoadGL(reinterpret_cast<GLADloadfunc>(loader));
  if (version == 0) fail("", backend, "could not load the OpenGL entry points");
  const int major = GLAD_VERSION_MAJOR(version), minor = GLAD_VERSION_MINOR(version);
  if (major < 3 || (major == 3 && minor < 3))
    fail("", backend,
         "OpenGL 3.3 core is required, the context offers " + std::to_string(major) + "." +
             std::to_string(minor));
}

Image read_framebuffer(int width, int height) {
  Image image(width, height);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, width, height, GL_RGBA, GL_UNSIGNED_BYTE, image.pixels.data());
  check_gl("glReadPixels");
  image.flip_vertically();  // GL's first row is the bottom one
  return image;
}

void check_gl(const char* what) {
  GLenum first = glGetError();
  if (first == GL_NO_ERROR) return;
  while (glGetError() != GL_NO_ERROR) {
  }
  fail("", "OpenGL", std::string(what) + ": " + gl_error_name(first));
}

}  // namespace t2m::render
