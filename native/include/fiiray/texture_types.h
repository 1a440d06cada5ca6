// The texture types scene descriptions name, each declared once beside its implementation
// (src/textures/texture_*.cpp).
#pragma once
#include <string>
#include <vector>
#include "fiiray/mipmap.h"
#include "fiiray/param_schema.h"
#include "fiiray/params.h"
#include "fiiray/texture.h"

namespace fiiray {

// image: the texels of an image texture (nullptr for the procedural types).
using TextureFactory = TexturePtr (*)(const ParamMap& params, ImageData* image);
using TextureType = DeclaredType<TextureFactory>;

const TextureType& image_texture();         // texture_image.cpp
const TextureType& checkerboard_texture();  // texture_checkerboard.cpp
const TextureType& constant_texture();      // texture_constant.cpp
const TextureType& scale_texture();         // texture_scale.cpp
const TextureType& vertex_color_texture();  // texture_vertex_color.cpp
// Every texture type, in the order the docs list them.
const std::vector<const TextureType*>& texture_types();

// Validates parameters and builds a texture; `image` only for the image type.
TexturePtr make_texture(const std::string& type, const ParamMap& params, ImageData* image);

// The `scale` texture's product of two inputs, for materials that scale a texture themselves.
TexturePtr scaled_texture(SpectrumInput a, SpectrumInput b);

}  // namespace fiiray
