// Rough plastic (Mitsuba 3's roughplastic): a diffuse base under a rough dielectric coat. The
// coat reflects as a rough dielectric interface, F(wo.m) D(m) G2 / (4 cos_o cos_i), tinted by
// specularReflectance. The base is seen through the coat's directional transmittance t(mu), the
// share of light the rough interface refracts at that angle (single scattering, tabulated at
// construction over 64 cosines as Mitsuba does); light reflected back down by the coat's inside,
// whose cosine-weighted average R_int is tabulated alike, is re-scattered:
//   f_diffuse = rho' / pi t(cos_o) t(cos_i) / eta^2,  rho' = rho / (1 - R_int)
// (or rho / (1 - rho R_int) with `nonlinear`). Isotropic roughness only, as in Mitsuba: the
// tables are per alpha, so alpha is a constant here.
#include <array>
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "microfacet_params.h"
#include "plastic_coat.h"
#include "two_sided.h"

namespace fiiray {
namespace {

constexpr int kRes = 64;  // cosines j / (kRes - 1) of the transmittance table

// Single-scattering reflectance (transmit = false) or transmittance of a rough interface of
// relative ior eta lit from wi: the expected F G1(wr) (or (1 - F) G1(wt)) over wi's visible
// normals, by the midpoint rule on strata x strata points.
float interface_albedo(const Microfacet& mf, const Vec3& wi, float eta, bool transmit, int strata) {
    double sum = 0;
    for (int a = 0; a < strata; ++a)
        for (int b = 0; b < strata; ++b) {
            Vec3 m = mf.sample_visible(wi, Vec2((a + 0.5f) / strata, (b + 0.5f) / strata));
            float c = dot(wi, m);
            if (!(c > 0)) continue;
            float f = fresnel_dielectric(c, eta);
            if (!transmit) {
                Vec3 wr = reflect(wi, m);
                if (wr.z > 0) sum += f * mf.G1(wr);
                continue;
            }
            float sin2_t = (1 - c * c) / (eta * eta);
            if (sin2_t >= 1) continue;
            Vec3 wt = -wi / eta + m * (c / eta - std::sqrt(1 - sin2_t));
            if (wt.z < 0) sum += (1 - f) * mf.G1(wt);
        }
    return float(sum / (strata * strata));
}

class RoughPlastic final : public BSDF {
public:
    RoughPlastic(MicrofacetType type, float alpha, bool visible, bool separable, float ior, SpectrumInput diffuse,
                 SpectrumInput specular, bool nonlinear)
        : mf_(type, alpha, alpha, separable), visible_(visible), eta_(ior), diffuse_(std::move(diffuse)),
          specular_(std::move(specular)), weight_(specular_sampling_weight(diffuse_, specular_)), nonlinear_(nonlinear) {
        // Mitsuba's tables: t at kRes cosines from outside; R_int = 2 mean(R(mu) mu) from inside.
        double r_int = 0;
        for (int j = 0; j < kRes; ++j) {
            float mu = std::max(1e-6f, float(j) / (kRes - 1));
            Vec3 w(std::sqrt(1 - mu * mu), 0, mu);
            t_ext_[j] = interface_albedo(mf_, w, eta_, true, 32);
            r_int += interface_albedo(mf_, w, 1 / eta_, false, 32) * mu;
        }
        r_int_ = float(2 * r_int / kRes);
    }

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (!(wo.z > 0 && wi.z > 0)) return {};
        return eval_up(diffuse_.eval(ctx.tex), specular_.eval(ctx.tex), wo, wi);
    }
    float pdf(const BSDFContext&, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (!(wo.z > 0 && wi.z > 0)) return 0;
        return pdf_up(wo, wi);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo_in, float uc, Vec2 u) const override {
        if (wo_in.z == 0) return std::nullopt;
        Vec3 wo = {wo_in.x, wo_in.y, std::fabs(wo_in.z)};
        Vec3 wi = uc < coat_probability(1 - transmittance(wo.z), weight_) ? reflect(wo, mf_.sample(visible_, wo, u))
                                                                          : sample_cosine_hemisphere(u);
        if (!(wi.z > 0)) return std::nullopt;
        float p = pdf_up(wo, wi);
        if (!(p > 0)) return std::nullopt;
        Spectrum f = eval_up(diffuse_.eval(ctx.tex), specular_.eval(ctx.tex), wo, wi);
        if (wo_in.z < 0) wi.z = -wi.z;
        return BSDFSample{wi, f / p, p, false};
    }

private:
    float transmittance(float mu) const {
        float x = std::clamp(mu, 0.0f, 1.0f) * (kRes - 1);
        int i = std::min(int(x), kRes - 2);
        return t_ext_[i] + (x - i) * (t_ext_[i + 1] - t_ext_[i]);
    }
    Spectrum eval_up(const Spectrum& rho, const Spectrum& tint, const Vec3& wo, const Vec3& wi) const {
        Vec3 m = normalize(wo + wi);
        float c = dot(wo, m);
        Spectrum f;
        if (c > 0) f = tint * (fresnel_dielectric(c, eta_) * mf_.D(m) * mf_.G2(wo, wi) / (4 * wo.z));
        Spectrum denom = nonlinear_ ? Spectrum(1.0f) - rho * r_int_ : Spectrum(1 - r_int_);
        float t = transmittance(wo.z) * transmittance(wi.z);
        return f + rho / denom * (kInvPi * t * wi.z / (eta_ * eta_));
    }
    float pdf_up(const Vec3& wo, const Vec3& wi) const {
        float ps = coat_probability(1 - transmittance(wo.z), weight_);
        Vec3 m = normalize(wo + wi);
        float c = dot(wo, m);
        float p_coat = c > 0 ? mf_.pdf(visible_, wo, m) / (4 * c) : 0;
        return ps * p_coat + (1 - ps) * cosine_hemisphere_pdf(wi.z);
    }

    Microfacet mf_;
    bool visible_;
    float eta_;
    SpectrumInput diffuse_, specular_;
    float weight_;
    bool nonlinear_;
    std::array<float, kRes> t_ext_;
    float r_int_;
};

}  // namespace

BSDFPtr make_rough_plastic(MicrofacetType type, float alpha, bool sample_visible, bool separable, float ior,
                           const SpectrumInput& diffuse, const SpectrumInput& specular, bool nonlinear) {
    return std::make_shared<RoughPlastic>(type, alpha, sample_visible, separable, ior, diffuse, specular, nonlinear);
}

const MaterialType& rough_plastic_material() {
    static const RoughnessSpecs& r = roughness_specs(false);
    static const PlasticSpecs& c = plastic_specs();
    static const MaterialType type{
        {"material", "roughplastic", "diffuse base under a rough dielectric coat (Mitsuba's roughplastic)",
         {c.ior, c.diffuse, c.specular, c.nonlinear, r.alpha, r.distribution, r.sample_visible, r.shadowing}},
        [](const ParamMap& p, const std::vector<Material>&) {
            MicrofacetType t = p.choice(r.distribution) == "ggx" ? MicrofacetType::GGX : MicrofacetType::Beckmann;
            return reflector(make_rough_plastic(t, static_cast<float>(p.number(r.alpha)), p.flag(r.sample_visible),
                                                p.choice(r.shadowing) == "separable",
                                                static_cast<float>(p.number(c.ior)), p.colour_input(c.diffuse),
                                                p.colour_input(c.specular), p.flag(c.nonlinear)));
        }};
    return type;
}

}  // namespace fiiray
