// The one include for OpenGL in render/: the glad loader generated at build time (OpenGL 3.3 core).
// Renderer code includes this, never GLFW or OSMesa headers: those live behind render/context.h.
#pragma once

#include <glad/gl.h>
