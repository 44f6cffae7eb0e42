// render/osmesa_library: libOSMesa is opened when the first offscreen context is made, not linked
// (linked, it maps Mesa and LLVM into every t2m process); a file that is not there, or is not
// OSMesa, is an error that names it.
#include "render/osmesa_library.h"

#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "expect_error.h"
#include "render/gl.h"
#include "render/osmesa_context.h"

namespace {

using t2m::test::expect_error_with;

bool osmesa_is_mapped() {
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);)
    if (line.find("libOSMesa") != std::string::npos) return true;
  return false;
}

TEST(OsmesaLibraryInvalid, AFileThatIsNotThereIsAnErrorNamingIt) {
  expect_error_with([] { t2m::render::open_osmesa_library("libt2m-no-such-osmesa.so.8"); },
                    {"libt2m-no-such-osmesa.so.8", "cannot be opened", "install libosmesa6"});
}

TEST(OsmesaLibraryInvalid, ALibraryWithoutOsmesaIsAnErrorNamingTheFunction) {
  // zlib is in every process of this project (render links GIF and zlib) and has no OSMesa symbols.
  expect_error_with([] { t2m::render::open_osmesa_library("libz.so.1"); },
                    {"libz.so.1", "OSMesaCreateContextAttribs", "not in the library"});
}

// The only test here that makes a context: before it, nothing in the process has mapped libOSMesa.
TEST(OsmesaLibrary, OpenedAtTheFirstContextNotBefore) {
  EXPECT_FALSE(osmesa_is_mapped()) << "libOSMesa is mapped before any offscreen context: is it linked again?";
  t2m::render::OsmesaContext context({32, 16});
  EXPECT_TRUE(osmesa_is_mapped());
  EXPECT_EQ(context.framebuffer_size(), glm::ivec2(32, 16));
  EXPECT_NE(context.gl_description().find("OpenGL"), std::string::npos) << context.gl_description();
  // The functions came from the library the build found, under its soname.
  EXPECT_EQ(std::string(t2m::render::osmesa_library_file()).rfind("libOSMesa.so", 0), 0u);
  const t2m::render::OsmesaLibrary& lib = t2m::render::osmesa_library();
  EXPECT_NE(lib.get_proc_address("glClear"), nullptr);
  // A clear to a colour reads back as that colour: the context draws.
  glClearColor(1.0f, 0.0f, 0.0f, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT);
  context.swap_buffers();
  const t2m::render::Image image = context.read_pixels();
  ASSERT_EQ(image.pixels.size(), std::size_t{32} * 16 * 4);
  EXPECT_EQ(image.pixels[0], 255);
  EXPECT_EQ(image.pixels[1], 0);
  EXPECT_EQ(image.pixels[3], 255);
}

}  // namespace
