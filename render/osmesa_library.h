// libOSMesa opened at run time, when the first offscreen context is made, instead of linked: a linked
// libOSMesa maps Mesa and LLVM into every t2m process (about 3,300 page faults and 45 ms at each
// start of `t2m sample`, `t2m --help`, ...), although only `t2m render`, `t2m info` and the tests draw
// offscreen.
#pragma once

#include <string>

struct osmesa_context;  // <GL/osmesa.h>'s OSMesaContext points to it

namespace t2m::render {

// The five OSMesa functions the offscreen context calls, with <GL/osmesa.h>'s types spelled out
// (GLint = int, GLenum = unsigned, GLsizei = int, GLboolean = unsigned char), so this header needs no
// GL header.
struct OsmesaLibrary {
  osmesa_context* (*create_context_attribs)(const int* attribs, osmesa_context* share) = nullptr;
  void (*destroy_context)(osmesa_context* context) = nullptr;
  unsigned char (*make_current)(osmesa_context* context, void* buffer, unsigned type, int width,
                                int height) = nullptr;
  void (*pixel_store)(int name, int value) = nullptr;
  void (*(*get_proc_address)(const char* name))() = nullptr;
};

// The library file the offscreen context opens: the soname of the libOSMesa found at build time.
const char* osmesa_library_file();

// Opens `file` (a soname or a path, as dlopen takes it) and finds the five functions; throws
// t2m::Error naming the file and what is missing. The handle is kept for the life of the process.
OsmesaLibrary open_osmesa_library(const std::string& file);

// osmesa_library_file() opened once, the first time it is asked for (thread-safe); throws as
// open_osmesa_library, and tries again at the next call.
const OsmesaLibrary& osmesa_library();

}  // namespace t2m::render
