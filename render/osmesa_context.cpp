#include "render/osmesa_context.h"

#include <vector>

#include "render/gl.h"  // before osmesa.h: glad's header must come first
#include <GL/osmesa.h>  // its constants; the functions come from osmesa_library(), not the linker

#include "render/osmesa_library.h"
#include "skeleton/error.h"

namespace t2m::render {

struct OsmesaContext::Impl {
  const OsmesaLibrary& lib = osmesa_library();  // opened at the first context (throws if absent)
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer;  // RGBA8, the default framebuffer's storage
};

OsmesaContext::OsmesaContext(glm::ivec2 size) : impl_(std::make_unique<Impl>()), size_(size) {
  if (size.x <= 0 || size.y <= 0) fail("", "OSMesa", "the buffer size must be positive");
  const int attribs[] = {OSMESA_FORMAT,        OSMESA_RGBA,
                         OSMESA_DEPTH_BITS,    24,
                         OSMESA_STENCIL_BITS,  8,
                         OSMESA_ACCUM_BITS,    0,
                         OSMESA_PROFILE,       OSMESA_CORE_PROFILE,
                         OSMESA_CONTEXT_MAJOR_VERSION, 3,
                         OSMESA_CONTEXT_MINOR_VERSION, 3,
                         0};
  impl_->context = impl_->lib.create_context_attribs(attribs, nullptr);
  if (!impl_->context)
    fail("", "OSMesa", "cannot create an OpenGL 3.3 core profile context (is libosmesa6 installed?)");
  make_current();
  load_gl(impl_->lib.get_proc_address, backend_name());
  // OSMesa's buffer already has GL's bottom-up row order; keep it so read_framebuffer's flip applies.
  impl_->lib.pixel_store(OSMESA_Y_UP, 1);
}

OsmesaContext::~OsmesaContext() {
  if (impl_->context) impl_->lib.destroy_context(impl_->context);
}

void OsmesaContext::make_current() {
  impl_->buffer.resize(static_cast<std::size_t>(size_.x) * size_.y * 4);
  if (!impl_->lib.make_current(impl_->context, impl_->buffer.data(), GL_UNSIGNED_BYTE, size_.x, size_.y))
    fail("", "OSMesa", "cannot make the context current");
}

void OsmesaContext::resize(glm::ivec2 size) {
  if (size.x <= 0 || size.y <= 0) fail("", "OSMesa", "the buffer size must be positive");
  size_ = size;
  make_current();
}

Image OsmesaContext::read_pixels() {
  glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
  return read_framebuffer(size_.x, size_.y);
}

void OsmesaContext::swap_buffers() { glFinish(); }

}  // namespace t2m::render
