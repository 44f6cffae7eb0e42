// The GLSL sources of shaders/, embedded into the library at build time (render/embed_shaders.cmake),
// so that an installed binary does not depend on where the source tree is.
#pragma once

#include <string_view>
#include <vector>

namespace t2m::render {

struct EmbeddedShader {
  std::string_view name;    // file name in shaders/, e.g. "body.vert"
  std::string_view source;
};

const std::vector<EmbeddedShader>& embedded_shaders();

// The source of shaders/<name>; throws t2m::Error for an unknown name.
std::string_view shader_source(std::string_view name);

}  // namespace t2m::render
