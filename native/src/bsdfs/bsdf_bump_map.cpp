// Bump maps: the surface displaced along its normal by scale * height(u, v), shaded with the
// displaced surface's normal n' = dp'/du x dp'/dv (Blinn 1978), the displacement's own
// curvature terms left out as Mitsuba's bumpmap does. The normal stays on the shading normal's
// side.
#include "fiiray/material_types.h"
#include "perturbed_frame.h"

namespace fiiray {
namespace {

class BumpMap final : public PerturbedFrameBSDF {
public:
    BumpMap(BSDFPtr nested, FloatInput height, float scale)
        : PerturbedFrameBSDF(std::move(nested)), height_(std::move(height)), scale_(scale) {}

protected:
    Frame frame(const BSDFContext& ctx) const override {
        Vec2 g = height_.gradient(ctx.tex) * scale_;
        Vec3 dpdu = is_black(ctx.dpdu) ? Vec3(1, 0, 0) : ctx.dpdu;
        Vec3 dpdv = is_black(ctx.dpdv) ? Vec3(0, 1, 0) : ctx.dpdv;
        // In the local frame the normal is z: replace each derivative's normal part by the slope.
        Vec3 du(dpdu.x, dpdu.y, g.x), dv(dpdv.x, dpdv.y, g.y);
        Vec3 n = cross(du, dv);
        float len = length(n);
        n = len > 0 && std::isfinite(len) ? n / len : Vec3(0, 0, 1);
        if (n.z < 0) n = -n;
        return frame_around(n, ctx);
    }

private:
    FloatInput height_;
    float scale_;
};

}  // namespace

const MaterialType& bump_map_material() {
    static const ParamSpec material = material_reference_param("material", "the material that is bumped");
    static const ParamSpec height =
        number_param("height", 0.0, -1e9, 1e9, "the displacement along the normal (a texture)").textured();
    static const ParamSpec scale =
        number_param("scale", 1.0, -1e6, 1e6, "scene units of displacement per unit of `height`");
    static const MaterialType type{
        {"material", "bumpmap", "a material shaded as if displaced by a height texture", {material, height, scale}},
        [](const ParamMap& p, const std::vector<Material>& earlier) {
            return reflector(std::make_shared<BumpMap>(nested_bsdf(p, material, earlier), p.number_input(height),
                                                       static_cast<float>(p.number(scale))));
        }};
    return type;
}

}  // namespace fiiray
