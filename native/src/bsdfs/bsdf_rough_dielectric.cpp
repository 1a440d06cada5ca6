// Rough dielectric interface (Mitsuba 3's roughdielectric), after Walter et al. 2007,
// "Microfacet Models for Refraction through Rough Surfaces": the microfacet normal m is the
// generalised half vector of wo and wi (wo + eta' wi, eta' the ior ratio across), and
//   reflection    f = F D(m) G2 / (4 |cos_o| |cos_i|)
//   transmission  f = (1 - F) D(m) G2 |wi.m| |wo.m| / (|cos_o| |cos_i| (wi.m + wo.m / eta')^2),
// scaled by 1 / eta'^2 when transporting radiance, as the smooth glass is, and tinted by
// specularReflectance and specularTransmittance. Beyond the critical angle F = 1 (total internal
// reflection). Sampling draws m from the visible normals (or D cos), then reflects with
// probability F(wo.m), else refracts. The geometry (half vector, Jacobians, refraction) is
// microfacet_interface.h's, which the principled material's transmission shares.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "microfacet_interface.h"
#include "microfacet_params.h"

namespace fiiray {
namespace {

class RoughDielectric final : public BSDF {
public:
    RoughDielectric(MicrofacetRoughness roughness, float ior, SpectrumInput reflect_tint, SpectrumInput transmit_tint)
        : rough_(std::move(roughness)), eta_(ior), r_tint_(std::move(reflect_tint)), t_tint_(std::move(transmit_tint)) {}

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        return eval_at(ctx, rough_.at(ctx.tex), wo, wi);
    }
    float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        return pdf_at(rough_.at(ctx.tex), wo, wi);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2 u) const override {
        if (wo.z == 0) return std::nullopt;
        Microfacet mf = rough_.at(ctx.tex);
        Vec3 m = mf.sample(rough_.sample_visible, wo, u);
        float cos_om = dot(wo, m);
        if (!(cos_om * wo.z > 0)) return std::nullopt;  // a normal wo cannot see (full-distribution sampling)
        Vec3 wi;
        float etap = 1;
        if (uc < fresnel_dielectric(cos_om, eta_)) {
            wi = reflect(wo, m);
            if (!same_hemisphere(wo, wi)) return std::nullopt;
        } else {
            std::optional<Vec3> t = refract_about(wo, m, eta_, etap);
            if (!t || !(t->z * wo.z < 0)) return std::nullopt;
            wi = *t;
        }
        float p = pdf_at(mf, wo, wi);
        if (!(p > 0)) return std::nullopt;
        return BSDFSample{wi, eval_at(ctx, mf, wo, wi) / p, p, false, etap};
    }

    // Anisotropic roughness follows dp/du, so the shading frame must too.
    bool needs_tangents() const override { return !rough_.isotropic; }

private:
    Spectrum eval_at(const BSDFContext& ctx, const Microfacet& mf, const Vec3& wo, const Vec3& wi) const {
        std::optional<InterfacePair> p = interface_pair(wo, wi, eta_);
        if (!p) return {};
        float f = fresnel_dielectric(p->cos_om, eta_);
        float v = interface_value(mf, *p, wo, wi, ctx.mode);
        return p->reflection() ? r_tint_.eval(ctx.tex) * (f * v) : t_tint_.eval(ctx.tex) * ((1 - f) * v);
    }

    float pdf_at(const Microfacet& mf, const Vec3& wo, const Vec3& wi) const {
        std::optional<InterfacePair> p = interface_pair(wo, wi, eta_);
        if (!p) return 0;
        float f = fresnel_dielectric(p->cos_om, eta_);
        return (p->reflection() ? f : 1 - f) * mf.pdf(rough_.sample_visible, wo, p->m) * p->jacobian;
    }

    MicrofacetRoughness rough_;
    float eta_;
    SpectrumInput r_tint_, t_tint_;
};

}  // namespace

BSDFPtr make_rough_dielectric(const MicrofacetRoughness& roughness, float ior, const SpectrumInput& reflect_tint,
                              const SpectrumInput& transmit_tint) {
    return std::make_shared<RoughDielectric>(roughness, ior, reflect_tint, transmit_tint);
}

const MaterialType& rough_dielectric_material() {
    static const RoughnessSpecs& r = roughness_specs(true);
    // Mitsuba's default: BK7 glass (1.5046) in air (1.000277). At 1 the interface would vanish:
    // every facet would refract to the same direction, a delta this lobe cannot represent.
    static const ParamSpec ior = number_param(
        "ior", 1.5042, 1.001, 10.0, "index of refraction of the inside relative to the outside (Mitsuba's int_ior / ext_ior)");
    static const ParamSpec rt = reflectance_param("specularReflectance", 1.0f, "tint of the reflection").textured();
    static const ParamSpec tt = reflectance_param("specularTransmittance", 1.0f, "tint of the refraction").textured();
    static const MaterialType type{
        {"material", "roughdielectric", "rough glass: microfacet reflection and refraction (Mitsuba's roughdielectric)",
         {ior, rt, tt, r.alpha, r.alpha_u, r.alpha_v, r.distribution, r.sample_visible, r.shadowing}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_rough_dielectric(read_roughness(p, r), static_cast<float>(p.number(ior)),
                                                   p.colour_input(rt), p.colour_input(tt)));
        }};
    return type;
}

}  // namespace fiiray
