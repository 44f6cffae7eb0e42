#include "render/osmesa_library.h"

#include <dlfcn.h>

#include <mutex>
#include <type_traits>

#include "render/gl.h"  // before osmesa.h: glad's header must come first
#include <GL/osmesa.h>

#include "skeleton/error.h"

#ifndef T2M_OSMESA_SONAME
#define T2M_OSMESA_SONAME "libOSMesa.so.8"
#endif

namespace t2m::render {
namespace {

// The pointers' types are the header's own prototypes: a change in <GL/osmesa.h> fails here.
static_assert(std::is_same_v<decltype(OsmesaLibrary::create_context_attribs),
                             decltype(&OSMesaCreateContextAttribs)>);
static_assert(std::is_same_v<decltype(OsmesaLibrary::destroy_context), decltype(&OSMesaDestroyContext)>);
static_assert(std::is_same_v<decltype(OsmesaLibrary::make_current), decltype(&OSMesaMakeCurrent)>);
static_assert(std::is_same_v<decltype(OsmesaLibrary::pixel_store), decltype(&OSMesaPixelStore)>);
static_assert(std::is_same_v<decltype(OsmesaLibrary::get_proc_address), decltype(&OSMesaGetProcAddress)>);

template <typename F>
void find(void* handle, const std::string& file, const char* name, F& out) {
  void* symbol = ::dlsym(handle, name);
  if (!symbol) fail(file, name, "not in the library (is it Mesa's libOSMesa?)");
  out = reinterpret_cast<F>(symbol);
}

}  // namespace

const char* osmesa_library_file() { return T2M_OSMESA_SONAME; }

OsmesaLibrary open_osmesa_library(const std::string& file) {
  // RTLD_LOCAL: Mesa's symbols stay out of the global namespace, where GLFW's libGL would meet them.
  void* handle = ::dlopen(file.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = ::dlerror();
    fail(file, "OSMesa",
         std::string("cannot be opened (") + (why ? why : "unknown reason") +
             "): install libosmesa6 for offscreen rendering");
  }
  OsmesaLibrary lib;
  try {
    find(handle, file, "OSMesaCreateContextAttribs", lib.create_context_attribs);
    find(handle, file, "OSMesaDestroyContext", lib.destroy_context);
    find(handle, file, "OSMesaMakeCurrent", lib.make_current);
    find(handle, file, "OSMesaPixelStore", lib.pixel_store);
    find(handle, file, "OSMesaGetProcAddress", lib.get_proc_address);
  } catch (...) {
    ::dlclose(handle);
    throw;
  }
  return lib;  // the handle stays open: contexts and GL entry points point into it
}

const OsmesaLibrary& osmesa_library() {
  static std::mutex mutex;
  static OsmesaLibrary lib;
  std::lock_guard<std::mutex> lock(mutex);
  if (!lib.create_context_attribs) lib = open_osmesa_library(osmesa_library_file());
  return lib;
}

}  // namespace t2m::render
