// Perfect specular reflection, tinted.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"

namespace fiiray {
namespace {

class Mirror final : public BSDF {
public:
    explicit Mirror(SpectrumInput tint) : tint_(std::move(tint)) {}
    Spectrum eval(const BSDFContext&, const Vec3&, const Vec3&) const override { return {}; }
    float pdf(const BSDFContext&, const Vec3&, const Vec3&) const override { return 0; }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float, Vec2) const override {
        if (wo.z == 0) return std::nullopt;
        return BSDFSample{reflect_local(wo), tint_.eval(ctx.tex), 1.0f, true};
    }
    bool is_delta() const override { return true; }

private:
    SpectrumInput tint_;
};

}  // namespace

BSDFPtr make_mirror(const SpectrumInput& tint) { return std::make_shared<Mirror>(tint); }

const MaterialType& perfect_specular_material() {
    static const ParamSpec color = reflectance_param("color", 1.0f, "tint of the reflection").textured();
    static const MaterialType type{{"material", "perfectSpecular", "ideal mirror", {color}},
                                   [](const ParamMap& p, const std::vector<Material>&) {
                                       return reflector(make_mirror(p.colour_input(color)));
                                   }};
    return type;
}

}  // namespace fiiray
