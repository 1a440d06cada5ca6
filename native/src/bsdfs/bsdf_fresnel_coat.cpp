// Diffuse base under a smooth Fresnel mirror coat (the original fiiRay's SpecularBRDF).
// Mirror lobe: F(cos_o) * specular. Diffuse lobe: rho/pi (1 - F(cos_i)) (1 - F(cos_o)), which is
// reciprocal and keeps the total albedo at most F + (1 - F) rho <= 1.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "two_sided.h"

namespace fiiray {
namespace {

class FresnelCoat final : public BSDF {
public:
    FresnelCoat(SpectrumInput diffuse, SpectrumInput specular, float ior)
        : diffuse_(std::move(diffuse)), specular_(std::move(specular)), ior_(ior) {}
    Spectrum eval(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (wi.z <= 0 || wo.z <= 0) return {};
        float fo = fresnel_dielectric(wo.z, ior_), fi = fresnel_dielectric(wi.z, ior_);
        return diffuse_.eval(ctx.tex) * (kInvPi * (1 - fi) * (1 - fo) * wi.z);
    }
    float pdf(const BSDFContext&, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (wo.z <= 0) return 0;
        return (1 - fresnel_dielectric(wo.z, ior_)) * cosine_hemisphere_pdf(wi.z);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2 u) const override {
        if (wo.z == 0) return std::nullopt;
        float fo = fresnel_dielectric(std::fabs(wo.z), ior_);
        if (uc < fo) return BSDFSample{reflect_local(wo), specular_.eval(ctx.tex), fo, true};
        Vec3 wi = sample_cosine_hemisphere(u);
        if (wi.z <= 0) return std::nullopt;
        float fi = fresnel_dielectric(wi.z, ior_);
        float pdf = (1 - fo) * cosine_hemisphere_pdf(wi.z);
        if (wo.z < 0) wi.z = -wi.z;
        return BSDFSample{wi, diffuse_.eval(ctx.tex) * (1 - fi), pdf, false};
    }
    bool has_delta() const override { return true; }

private:
    SpectrumInput diffuse_, specular_;
    float ior_;
};

}  // namespace

BSDFPtr make_fresnel_coat(const SpectrumInput& diffuse, const SpectrumInput& specular, float ior) {
    return std::make_shared<FresnelCoat>(diffuse, specular, ior);
}

const MaterialType& specular_material() {
    static const ParamSpec color = reflectance_param("color", 0.8f, "reflectance of the diffuse base").textured();
    static const ParamSpec specular_color = reflectance_param("specularColor", 1.0f, "tint of the mirror coat").textured();
    static const ParamSpec ior = ior_param("index of refraction of the coat");
    static const MaterialType type{
        {"material", "specular", "diffuse base under a Fresnel mirror coat", {color, specular_color, ior}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_fresnel_coat(p.colour_input(color), p.colour_input(specular_color),
                                                      static_cast<float>(p.number(ior))));
        }};
    return type;
}

}  // namespace fiiray
