#include "fiiray/texture_types.h"
#include <stdexcept>

namespace fiiray {

const std::vector<const TextureType*>& texture_types() {
    static const std::vector<const TextureType*> types = {&image_texture(), &checkerboard_texture(),
                                                          &constant_texture(), &scale_texture(),
                                                          &vertex_color_texture()};
    return types;
}

TexturePtr make_texture(const std::string& type, const ParamMap& params, ImageData* image) {
    const TextureType& t = find_type(texture_types(), "texture", type);
    params.reject_unknown(t.schema);
    if ((type == "image") != (image != nullptr))
        throw std::invalid_argument(type == "image" ? "an image texture needs its image"
                                                    : "only image textures take an image");
    return t.make(params, image);
}

}  // namespace fiiray
