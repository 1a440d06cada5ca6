// A mesh's vertex colours, interpolated across each triangle (Mitsuba's mesh_attribute
// "vertex_color", Blender's Color Attribute node). Meshes without colours read as white.
#include "fiiray/texture_types.h"

namespace fiiray {
namespace {

class VertexColorTexture final : public Texture {
public:
    Spectrum eval(const TextureEvalContext& ctx) const override { return ctx.vertex_color; }
    // Meshes hold colours in [0, 1] (checked as they are built).
    Spectrum min_value() const override { return Spectrum(0.0f); }
    Spectrum max_value() const override { return Spectrum(1.0f); }
};

}  // namespace

const TextureType& vertex_color_texture() {
    static const TextureType type{
        {"texture", "vertexColor", "the mesh's vertex colours, interpolated (white where a mesh has none)", {}},
        [](const ParamMap&, ImageData*) -> TexturePtr { return std::make_shared<VertexColorTexture>(); }};
    return type;
}

}  // namespace fiiray
