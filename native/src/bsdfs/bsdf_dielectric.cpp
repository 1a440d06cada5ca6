// Smooth dielectric (glass): Fresnel-weighted choice between specular reflection and refraction,
// with total internal reflection. Radiance is scaled by 1/eta^2 across the interface when
// transporting radiance (camera paths); importance is not.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class Dielectric final : public BSDF {
public:
    Dielectric(SpectrumInput tint, float ior) : tint_(std::move(tint)), eta_(ior) {}
    Spectrum eval(const BSDFContext&, const Vec3&, const Vec3&) const override { return {}; }
    float pdf(const BSDFContext&, const Vec3&, const Vec3&) const override { return 0; }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2) const override {
        if (wo.z == 0) return std::nullopt;
        float f = fresnel_dielectric(wo.z, eta_);
        if (uc < f) return BSDFSample{reflect_local(wo), Spectrum(1.0f), f, true};
        // Refraction: eta is the ratio of the ior on the transmitted side to the incident side.
        bool entering = wo.z > 0;
        float eta = entering ? eta_ : 1 / eta_;
        float cos_o = std::fabs(wo.z);
        float sin2_t = (1 - cos_o * cos_o) / (eta * eta);
        float cos_t = std::sqrt(std::max(0.0f, 1 - sin2_t));
        Vec3 wi = Vec3(-wo.x / eta, -wo.y / eta, entering ? -cos_t : cos_t);
        Spectrum w = tint_.eval(ctx.tex);
        if (ctx.mode == TransportMode::Radiance) w *= 1 / (eta * eta);
        return BSDFSample{wi, w, 1 - f, true, eta};
    }
    bool is_delta() const override { return true; }

private:
    SpectrumInput tint_;
    float eta_;
};

}  // namespace

BSDFPtr make_dielectric(const SpectrumInput& tint, float ior) { return std::make_shared<Dielectric>(tint, ior); }

const MaterialType& glass_material() {
    static const ParamSpec color = reflectance_param("color", 1.0f, "tint of the refracted light").textured();
    static const ParamSpec ior = ior_param("index of refraction of the inside");
    static const MaterialType type{
        {"material", "glass", "smooth dielectric: Fresnel-weighted reflection and refraction", {color, ior}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_dielectric(p.colour_input(color), static_cast<float>(p.number(ior))));
        }};
    return type;
}

}  // namespace fiiray
