// Rough conductor (Mitsuba 3's roughconductor): the microfacet reflector of Walter et al. 2007,
// "Microfacet Models for Refraction through Rough Surfaces",
//   f = F(wo.m) D(m) G2(wo, wi) / (4 cos_o cos_i),  m = the half vector,
// with the complex-IOR Fresnel reflectance of a conductor, tinted by specularReflectance, and the
// height-correlated G2 (Mitsuba uses the separable G1 G1, a few percent darker at grazing angles).
//
// Energy compensation (Kulla & Conty 2017, "Revisiting Physically Based Shading at Imageworks"):
// single scattering loses the light that bounces between microfacets (a third at alpha = 1). The
// lobe f_ms = F_ms (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - E_avg)) returns it, where E is the F = 1
// albedo (microfacet_albedo.h) and F_ms = F_avg^2 E_avg / (1 - F_avg (1 - E_avg)) the colour of
// light that bounced any number of times. It is reciprocal, and with F = 1 makes the albedo 1
// exactly. Mitsuba has no such term: `energyCompensation` is false for its scenes.
//
// Sampling: visible normals (or D cos) for the single-scattering lobe, the cosine hemisphere for
// the compensation with probability 1 - E(mu_o), its share of the energy when F = 1.
#include "conductor_ior.h"
#include "fiiray/bsdfs.h"
#include "fiiray/sampling.h"
#include "fresnel_conductor.h"
#include "microfacet_albedo.h"
#include "microfacet_params.h"
#include "two_sided.h"

namespace fiiray {
namespace {

class RoughConductor final : public BSDF {
public:
    RoughConductor(MicrofacetRoughness roughness, SpectrumInput eta, SpectrumInput k, SpectrumInput tint, bool compensate)
        : rough_(std::move(roughness)), ior_{std::move(eta), std::move(k)}, tint_(std::move(tint)), compensate_(compensate) {
        if (ior_.eta.is_constant() && ior_.k.is_constant())
            f_avg_ = average_fresnel_conductor(ior_.eta.eval({}), ior_.k.eval({}));
    }

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        return eval_at(at(ctx), wo, wi);
    }
    float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        return pdf_at(at(ctx), wo, wi);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo_in, float uc, Vec2 u) const override {
        if (!(std::fabs(wo_in.z) >= Microfacet::kMinCos)) return std::nullopt;
        Point s = at(ctx);
        Vec3 wo = {wo_in.x, wo_in.y, std::fabs(wo_in.z)};
        Vec3 wi = uc < ms_probability(s, wo.z) ? sample_cosine_hemisphere(u)
                              : reflect(wo, s.mf.sample(rough_.sample_visible, wo, u));
        if (!(wi.z > 0)) return std::nullopt;
        if (wo_in.z < 0) wi.z = -wi.z;
        float p = pdf_at(s, wo_in, wi);
        if (!(p > 0)) return std::nullopt;
        return BSDFSample{wi, eval_at(s, wo_in, wi) / p, p, false};
    }

    // Anisotropic roughness follows dp/du, so the shading frame must too.
    bool needs_tangents() const override { return !rough_.isotropic; }

private:
    // The inputs at one shading point, and what follows from them.
    struct Point {
        Microfacet mf;
        Spectrum eta, k, tint;
        float alpha = 0;  // isotropic equivalent, for the albedo table
    };
    Point at(const BSDFContext& ctx) const {
        Point s{rough_.at(ctx.tex), ior_.eta.eval(ctx.tex), ior_.k.eval(ctx.tex), tint_.eval(ctx.tex)};
        s.alpha = std::sqrt(s.mf.alpha_x() * s.mf.alpha_y());
        return s;
    }
    float ms_probability(const Point& s, float cos_o) const {
        return compensate_ ? 1 - microfacet_albedo(s.mf.type(), s.alpha, cos_o) : 0;
    }

    Spectrum eval_at(const Point& s, const Vec3& wo_in, const Vec3& wi_in) const {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (!(wo.z >= Microfacet::kMinCos && wi.z >= Microfacet::kMinCos)) return {};
        Vec3 m = normalize(wo + wi);
        float wm = dot(wo, m);
        Spectrum f;
        if (wm > 0) {
            Spectrum fr = fresnel_conductor(wm, s.eta, s.k);
            f = fr * (s.mf.D(m) * s.mf.G2(wo, wi) / (4 * wo.z));
        }
        if (compensate_) {
            bool constant = ior_.eta.is_constant() && ior_.k.is_constant();
            f += kulla_conty_lobe(s.mf.type(), s.alpha, wo.z, wi.z,
                                  constant ? f_avg_ : average_fresnel_conductor(s.eta, s.k));
        }
        return f * s.tint;
    }

    float pdf_at(const Point& s, const Vec3& wo_in, const Vec3& wi_in) const {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (!(wo.z >= Microfacet::kMinCos && wi.z >= Microfacet::kMinCos)) return 0;
        Vec3 m = normalize(wo + wi);
        float wm = dot(wo, m);
        float p = wm > 0 ? s.mf.pdf(rough_.sample_visible, wo, m) / (4 * wm) : 0;
        float p_ms = ms_probability(s, wo.z);
        return (1 - p_ms) * p + p_ms * cosine_hemisphere_pdf(wi.z);
    }

    MicrofacetRoughness rough_;
    ConductorIor ior_;
    SpectrumInput tint_;
    bool compensate_;
    Spectrum f_avg_;  // for constant eta and k
};

}  // namespace

BSDFPtr make_rough_conductor(const MicrofacetRoughness& roughness, const SpectrumInput& eta, const SpectrumInput& k,
                             const SpectrumInput& tint, bool energy_compensation) {
    return std::make_shared<RoughConductor>(roughness, eta, k, tint, energy_compensation);
}

const MaterialType& rough_conductor_material() {
    static const RoughnessSpecs& r = roughness_specs(true);
    static const ConductorSpecs& c = conductor_specs();
    static const ParamSpec compensate = bool_param(
        "energyCompensation", true,
        "add the light that scatters between microfacets (Kulla-Conty); Mitsuba has no such term: false to match it");
    static const MaterialType type{
        {"material", "roughconductor", "rough metal: microfacet reflection with the conductor Fresnel term (Mitsuba's roughconductor)",
         {c.material, c.eta, c.k, c.tint, r.alpha, r.alpha_u, r.alpha_v, r.distribution, r.sample_visible, r.shadowing, compensate}},
        [](const ParamMap& p, const std::vector<Material>&) {
            ConductorIor ior = read_conductor_ior(p);
            return reflector(make_rough_conductor(read_roughness(p, r), ior.eta, ior.k, p.colour_input(c.tint),
                                                  p.flag(compensate)));
        }};
    return type;
}

}  // namespace fiiray
