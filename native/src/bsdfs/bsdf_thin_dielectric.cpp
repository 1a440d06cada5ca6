// Thin dielectric sheet (Mitsuba 3's thindielectric): a smooth slab so thin that light leaves it
// where it entered. Summing the internal reflections of a slab with interface reflectance R gives
// R' = R + (1 - R)^2 R / (1 - R^2) = 2R / (1 + R) and T' = 1 - R'; transmission goes straight
// through (-wo), without refraction or radiance scaling.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class ThinDielectric final : public BSDF {
public:
    ThinDielectric(float ior, SpectrumInput reflect_tint, SpectrumInput transmit_tint)
        : eta_(ior), r_tint_(std::move(reflect_tint)), t_tint_(std::move(transmit_tint)) {}
    Spectrum eval(const BSDFContext&, const Vec3&, const Vec3&) const override { return {}; }
    float pdf(const BSDFContext&, const Vec3&, const Vec3&) const override { return 0; }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2) const override {
        if (wo.z == 0) return std::nullopt;
        float r = fresnel_dielectric(std::fabs(wo.z), eta_);
        r = r < 1 ? 2 * r / (1 + r) : 1;
        if (uc < r) return BSDFSample{reflect_local(wo), r_tint_.eval(ctx.tex), r, true};
        return BSDFSample{-wo, t_tint_.eval(ctx.tex), 1 - r, true};
    }
    bool is_delta() const override { return true; }

private:
    float eta_;
    SpectrumInput r_tint_, t_tint_;
};

}  // namespace

BSDFPtr make_thin_dielectric(float ior, const SpectrumInput& reflect_tint, const SpectrumInput& transmit_tint) {
    return std::make_shared<ThinDielectric>(ior, reflect_tint, transmit_tint);
}

const MaterialType& thin_dielectric_material() {
    static const ParamSpec ior = number_param(
        "ior", 1.5042, 1.0, 10.0, "index of refraction of the sheet relative to the outside (Mitsuba's int_ior / ext_ior)");
    static const ParamSpec rt = reflectance_param("specularReflectance", 1.0f, "tint of the reflection").textured();
    static const ParamSpec tt = reflectance_param("specularTransmittance", 1.0f, "tint of the transmission").textured();
    static const MaterialType type{
        {"material", "thindielectric", "thin glass sheet: reflection and straight-through transmission (Mitsuba's thindielectric)",
         {ior, rt, tt}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_thin_dielectric(static_cast<float>(p.number(ior)), p.colour_input(rt),
                                                  p.colour_input(tt)));
        }};
    return type;
}

}  // namespace fiiray
