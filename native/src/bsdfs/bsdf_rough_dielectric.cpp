// Rough dielectric interface (Mitsuba 3's roughdielectric), after Walter et al. 2007,
// "Microfacet Models for Refraction through Rough Surfaces": the microfacet normal m is the
// generalised half vector of wo and wi (wo + eta' wi, eta' the ior ratio across), and
//   reflection    f = F D(m) G2 / (4 |cos_o| |cos_i|)
//   transmission  f = (1 - F) D(m) G2 |wi.m| |wo.m| / (|cos_o| |cos_i| (wi.m + wo.m / eta')^2),
// scaled by 1 / eta'^2 when transporting radiance, as the smooth glass is, and tinted by
// specularReflectance and specularTransmittance. Beyond the critical angle F = 1 (total internal
// reflection). Sampling draws m from the visible normals (or D cos), then reflects with
// probability F(wo.m), else refracts.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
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
        float f = fresnel_dielectric(cos_om, eta_);
        Vec3 wi;
        bool reflected = uc < f;
        float etap = 1;
        if (reflected) {
            wi = reflect(wo, m);
            if (!same_hemisphere(wo, wi)) return std::nullopt;
        } else {
            // Refraction about m: etap is the ior ratio of the side entered to the side left.
            etap = cos_om > 0 ? eta_ : 1 / eta_;
            Vec3 n = cos_om > 0 ? m : -m;
            float c = std::fabs(cos_om);
            float sin2_t = (1 - c * c) / (etap * etap);
            if (sin2_t >= 1) return std::nullopt;
            float cos_t = std::sqrt(1 - sin2_t);
            wi = -wo / etap + n * (c / etap - cos_t);
            if (!(wi.z * wo.z < 0)) return std::nullopt;
        }
        float p = pdf_at(mf, wo, wi);
        if (!(p > 0)) return std::nullopt;
        return BSDFSample{wi, eval_at(ctx, mf, wo, wi) / p, p, false, etap};
    }

    // Anisotropic roughness follows dp/du, so the shading frame must too.
    bool needs_tangents() const override { return !rough_.isotropic; }

private:
    // The generalised half vector (upper hemisphere) of a pair, false where none is physical.
    bool half_vector(const Vec3& wo, const Vec3& wi, Vec3& m, float& etap) const {
        if (wo.z == 0 || wi.z == 0) return false;
        etap = wo.z * wi.z > 0 ? 1 : (wo.z > 0 ? eta_ : 1 / eta_);
        m = wi * etap + wo;
        float len2 = length_squared(m);
        if (!(len2 > 0)) return false;
        m = m / std::sqrt(len2);
        if (m.z < 0) m = -m;
        // Both directions on the sides of the microfacet their macro sides imply.
        return dot(m, wi) * wi.z > 0 && dot(m, wo) * wo.z > 0;
    }

    Spectrum eval_at(const BSDFContext& ctx, const Microfacet& mf, const Vec3& wo, const Vec3& wi) const {
        Vec3 m;
        float etap;
        if (!half_vector(wo, wi, m, etap)) return {};
        float cos_om = dot(wo, m), cos_im = dot(wi, m);
        float f = fresnel_dielectric(cos_om, eta_);
        float dg = mf.D(m) * mf.G2(wo, wi);
        if (etap == 1 && wo.z * wi.z > 0) return r_tint_.eval(ctx.tex) * (f * dg / (4 * std::fabs(wo.z)));
        float denom = cos_im + cos_om / etap;
        float ft = (1 - f) * dg * std::fabs(cos_im * cos_om) / (std::fabs(wo.z) * denom * denom);
        if (ctx.mode == TransportMode::Radiance) ft /= etap * etap;
        return t_tint_.eval(ctx.tex) * ft;
    }

    float pdf_at(const Microfacet& mf, const Vec3& wo, const Vec3& wi) const {
        Vec3 m;
        float etap;
        if (!half_vector(wo, wi, m, etap)) return 0;
        float cos_om = dot(wo, m), cos_im = dot(wi, m);
        float f = fresnel_dielectric(cos_om, eta_);
        float pm = mf.pdf(rough_.sample_visible, wo, m);
        if (wo.z * wi.z > 0) return f * pm / (4 * std::fabs(cos_om));
        float denom = cos_im + cos_om / etap;
        return (1 - f) * pm * std::fabs(cos_im) / (denom * denom);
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
