// Smooth plastic (Mitsuba 3's plastic): a diffuse base under a smooth dielectric coat. The coat
// reflects F(cos_o) specularly (tinted by specularReflectance); light it transmits scatters in
// the base, and what the coat reflects back down is re-scattered, so the base's reflectance rho
// becomes rho / (1 - F_dr) with F_dr the coat's hemispherical internal reflectance (or
// rho / (1 - rho F_dr) with `nonlinear`, which darkens and saturates as wet surfaces do):
//   f_diffuse = rho' / pi (1 - F(cos_o)) (1 - F(cos_i)) / eta^2.
// Reflects on either side, like the other opaque types.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "plastic_coat.h"
#include "two_sided.h"

namespace fiiray {
namespace {

// 2 int F(mu) mu dmu from inside a coat of relative ior eta: total internal reflection (F = 1)
// below the critical cosine, the midpoint rule in mu^2 above it.
float internal_diffuse_reflectance(float eta) {
    double s_c = 1 - 1 / (double(eta) * eta);  // critical cosine squared
    constexpr int n = 512;
    double sum = 0;
    for (int i = 0; i < n; ++i) {
        double s = s_c + (1 - s_c) * (i + 0.5) / n;
        sum += fresnel_dielectric(float(std::sqrt(s)), 1 / eta);
    }
    return float(s_c + (1 - s_c) * sum / n);
}

class Plastic final : public BSDF {
public:
    Plastic(float ior, SpectrumInput diffuse, SpectrumInput specular, bool nonlinear)
        : eta_(ior), fdr_int_(internal_diffuse_reflectance(ior)), diffuse_(std::move(diffuse)),
          specular_(std::move(specular)), weight_(specular_sampling_weight(diffuse_, specular_)), nonlinear_(nonlinear) {}

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (!(wo.z > 0 && wi.z > 0)) return {};
        return diffuse_at(diffuse_.eval(ctx.tex), wo.z, wi.z);
    }
    float pdf(const BSDFContext&, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (!(wo.z > 0 && wi.z > 0)) return 0;
        return (1 - coat_probability(fresnel_dielectric(wo.z, eta_), weight_)) * cosine_hemisphere_pdf(wi.z);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2 u) const override {
        if (wo.z == 0) return std::nullopt;
        float cos_o = std::fabs(wo.z);
        float fo = fresnel_dielectric(cos_o, eta_);
        float ps = coat_probability(fo, weight_);
        if (uc < ps) return BSDFSample{reflect_local(wo), specular_.eval(ctx.tex) * (fo / ps), ps, true};
        Vec3 wi = sample_cosine_hemisphere(u);
        if (!(wi.z > 0)) return std::nullopt;
        float p = (1 - ps) * cosine_hemisphere_pdf(wi.z);
        Spectrum f = diffuse_at(diffuse_.eval(ctx.tex), cos_o, wi.z);
        if (wo.z < 0) wi.z = -wi.z;
        return BSDFSample{wi, f / p, p, false};
    }
    bool has_delta() const override { return true; }

private:
    // f cos_i of the base seen through the coat.
    Spectrum diffuse_at(Spectrum rho, float cos_o, float cos_i) const {
        Spectrum denom = nonlinear_ ? Spectrum(1.0f) - rho * fdr_int_ : Spectrum(1 - fdr_int_);
        float t = (1 - fresnel_dielectric(cos_o, eta_)) * (1 - fresnel_dielectric(cos_i, eta_));
        return rho / denom * (kInvPi * t * cos_i / (eta_ * eta_));
    }

    float eta_, fdr_int_;
    SpectrumInput diffuse_, specular_;
    float weight_;
    bool nonlinear_;
};

}  // namespace

BSDFPtr make_plastic(float ior, const SpectrumInput& diffuse, const SpectrumInput& specular, bool nonlinear) {
    return std::make_shared<Plastic>(ior, diffuse, specular, nonlinear);
}

const PlasticSpecs& plastic_specs() {
    static const PlasticSpecs specs{
        number_param("ior", 1.4896, 1.0, 10.0,
                     "index of refraction of the coat relative to the outside (Mitsuba's int_ior / ext_ior; its "
                     "default: polypropylene, 1.49, in air)"),
        reflectance_param("diffuseReflectance", 0.5f, "reflectance of the base").textured(),
        reflectance_param("specularReflectance", 1.0f, "tint of the coat's reflection (1 for physical realism)")
            .textured(),
        bool_param("nonlinear", false,
                   "the base's reflectance darkens and saturates through internal scattering, as when wet")};
    return specs;
}

const MaterialType& plastic_material() {
    static const PlasticSpecs& c = plastic_specs();
    static const MaterialType type{
        {"material", "plastic", "diffuse base under a smooth dielectric coat (Mitsuba's plastic)",
         {c.ior, c.diffuse, c.specular, c.nonlinear}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_plastic(static_cast<float>(p.number(c.ior)), p.colour_input(c.diffuse),
                                          p.colour_input(c.specular), p.flag(c.nonlinear)));
        }};
    return type;
}

}  // namespace fiiray
