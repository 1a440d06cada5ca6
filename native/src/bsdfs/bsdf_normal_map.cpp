// Tangent-space normal maps: a texel (r, g, b) is the normal 2 (r, g, b) - 1 in the frame of
// the tangent (dp/du), a bitangent and the shading normal. The bitangent is MikkTSpace's
// (Blender's bakes: on dp/dv's side, flipped where uvs are mirrored) or Mitsuba's (always
// n x tangent); the two differ only on mirrored uvs, such as Mitsuba's flipped OBJ v.
#include "fiiray/material_types.h"
#include "perturbed_frame.h"

namespace fiiray {
namespace {

class NormalMap final : public PerturbedFrameBSDF {
public:
    NormalMap(BSDFPtr nested, SpectrumInput normals, float strength, bool mikktspace)
        : PerturbedFrameBSDF(std::move(nested)), normals_(std::move(normals)), strength_(strength),
          mikktspace_(mikktspace) {}

protected:
    Frame frame(const BSDFContext& ctx) const override {
        Vec3 mapped = normals_.eval(ctx.tex) * 2.0f - Vec3(1.0f);
        if (mikktspace_) mapped.y *= ctx.bitangent_sign;
        // Blender's Strength: from the unperturbed normal (0 ) to the map's (1) and beyond.
        Vec3 n = Vec3(0, 0, 1) + (mapped - Vec3(0, 0, 1)) * strength_;
        float len = length(n);
        n = len > 0 && std::isfinite(len) && n.z > -len ? n / len : Vec3(0, 0, 1);
        return frame_around(n, ctx);
    }

private:
    SpectrumInput normals_;
    float strength_;
    bool mikktspace_;
};

}  // namespace

const MaterialType& normal_map_material() {
    static const ParamSpec material = material_reference_param("material", "the material whose normals are replaced");
    static const ParamSpec normals =
        colour_param("normals", 0.5f, 0.0f, 1.0f,
                     "tangent-space normals as colours (a texture with colorSpace=\"linear\")")
            .textured();
    static const ParamSpec strength =
        number_param("strength", 1.0, 0.0, 10.0, "how far the normals turn toward the map's: 0 none, 1 fully");
    static const ParamSpec tangent_space =
        enum_param("tangentSpace", "mikktspace", {"mikktspace", "mitsuba"},
                   "the bitangent: MikkTSpace's (Blender's bakes) or Mitsuba's (n × tangent, also on mirrored uvs)");
    static const MaterialType type{
        {"material", "normalmap", "a material with its shading normals read from a tangent-space normal map",
         {material, normals, strength, tangent_space}},
        [](const ParamMap& p, const std::vector<Material>& earlier) {
            return reflector(std::make_shared<NormalMap>(nested_bsdf(p, material, earlier), p.colour_input(normals),
                                                         static_cast<float>(p.number(strength)),
                                                         p.choice(tangent_space) == "mikktspace"));
        }};
    return type;
}

}  // namespace fiiray
