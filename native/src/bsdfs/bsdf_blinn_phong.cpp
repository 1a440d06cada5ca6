// Energy-bounded Blinn-Phong. The lobe is a normalised half-vector distribution
// D(h) = (n+1)/(2 pi) cos^n(theta_h) over solid angle, and the BRDF follows Ashikhmin & Shirley
// (2000): f = D(h) F / (4 (h.wi) max(cos_i, cos_o)). It is reciprocal, and sampling h from D gives
// the weight F cos_i / max(cos_i, cos_o) <= F, so the lobe never creates energy for any exponent.
// Plastic adds a diffuse base rho/pi (1 - F(cos_i)) (1 - F(cos_o)) under the Fresnel-weighted lobe.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "two_sided.h"

namespace fiiray {
namespace {

class BlinnPhong final : public BSDF {
public:
    BlinnPhong(SpectrumInput diffuse, SpectrumInput specular, float exponent, float ior, bool metal)
        : diffuse_(metal ? SpectrumInput() : std::move(diffuse)), specular_(std::move(specular)), n_(exponent),
          ior_(ior), metal_(metal) {}

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (wi.z <= 0 || wo.z <= 0) return {};
        Vec3 h = wo + wi;
        float hw = half_vector_cosine(wo, wi);
        Spectrum f = specular_.eval(ctx.tex) * (lobe_fresnel(hw) * distribution(h) * wi.z / (4 * hw * std::max(wi.z, wo.z)));
        if (!metal_)
            f += diffuse_.eval(ctx.tex) * (kInvPi * (1 - fresnel_dielectric(wi.z, ior_)) *
                             (1 - fresnel_dielectric(wo.z, ior_)) * wi.z);
        return f;
    }

    float pdf(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (wo.z <= 0 || wi.z <= 0) return 0;
        float ps = lobe_probability(ctx, wo.z);
        Vec3 h = wo + wi;
        float p = ps * distribution(h) / (4 * half_vector_cosine(wo, wi));
        if (ps < 1) p += (1 - ps) * cosine_hemisphere_pdf(wi.z);
        return p;
    }

    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo_in, float uc, Vec2 u) const override {
        if (wo_in.z == 0) return std::nullopt;
        bool flipped = wo_in.z < 0;
        Vec3 wo = {wo_in.x, wo_in.y, std::fabs(wo_in.z)};
        Vec3 wi;
        if (uc < lobe_probability(ctx, wo.z)) {
            // cos(theta_h) = u^(1/(n+1)), in double so huge exponents keep their resolution.
            double cos_h = std::pow(double(u.x), 1.0 / (double(n_) + 1.0));
            double sin_h = std::sqrt(std::max(0.0, 1.0 - cos_h * cos_h));
            float phi = 2 * kPi * u.y;
            Vec3 h(float(sin_h * std::cos(phi)), float(sin_h * std::sin(phi)), float(cos_h));
            wi = reflect(wo, h);
        } else {
            wi = sample_cosine_hemisphere(u);
        }
        if (wi.z <= 0) return std::nullopt;
        Vec3 wi_out = flipped ? Vec3(wi.x, wi.y, -wi.z) : wi;
        float p = pdf(ctx, wo_in, wi_out);
        if (!(p > 0)) return std::nullopt;
        return BSDFSample{wi_out, eval(ctx, wo_in, wi_out) / p, p, false};
    }


private:
    // h.wi = h.wo = |wo + wi| / 2 for unit wo, wi; computed so, in double, it stays exact and
    // positive where wo + wi nearly cancels (near retro-reflection at grazing angles).
    static float half_vector_cosine(const Vec3& wo, const Vec3& wi) {
        double x = double(wo.x) + wi.x, y = double(wo.y) + wi.y, z = double(wo.z) + wi.z;
        return static_cast<float>(0.5 * std::sqrt(x * x + y * y + z * z));
    }

    // D of the (unnormalised) half vector h. cos^n is evaluated from sin^2, which keeps its
    // resolution where a float cosine rounds to 1 (exponents up to 1e7 have lobes that narrow).
    float distribution(const Vec3& h) const {
        double len2 = double(h.x) * h.x + double(h.y) * h.y + double(h.z) * h.z;
        if (!(h.z > 0) || !(len2 > 0)) return 0;
        if (n_ == 0) return 0.5f * kInvPi;
        double sin2 = (double(h.x) * h.x + double(h.y) * h.y) / len2;
        double cos_n = std::exp(0.5 * double(n_) * std::log1p(-std::min(sin2, 1.0)));
        return static_cast<float>((double(n_) + 1) * (0.5 / 3.14159265358979323846) * cos_n);
    }
    float lobe_fresnel(float cos_hw) const { return metal_ ? 1.0f : fresnel_dielectric(cos_hw, ior_); }
    // Chance of sampling the lobe rather than the diffuse base, from the lobes' rough weights.
    float lobe_probability(const BSDFContext& ctx, float cos_o) const {
        if (metal_) return 1;
        float s = luminance(specular_.eval(ctx.tex)) * fresnel_dielectric(cos_o, ior_);
        float d = luminance(diffuse_.eval(ctx.tex)) * (1 - fresnel_dielectric(cos_o, ior_));
        if (s + d <= 0) return 0.5f;
        return std::clamp(s / (s + d), 0.1f, 0.9f);
    }
    SpectrumInput diffuse_, specular_;
    float n_, ior_;
    bool metal_;
};

}  // namespace

BSDFPtr make_blinn_phong(const SpectrumInput& diffuse, const SpectrumInput& specular, float exponent, float ior,
                         bool metal) {
    return std::make_shared<BlinnPhong>(diffuse, specular, exponent, ior, metal);
}

const MaterialType& phong_material() {
    static const ParamSpec color = reflectance_param("color", 0.5f, "reflectance of the diffuse base (plastic only)").textured();
    static const ParamSpec specular_color = reflectance_param("specularColor", 0.5f, "tint of the lobe").textured();
    static const ParamSpec exponent =
        number_param("exponent", 50.0, 0.0, 1e7, "sharpness of the lobe: 0 ≈ diffuse, large ≈ mirror");
    static const ParamSpec ior = ior_param("index of refraction of the Fresnel weights (plastic only)");
    static const ParamSpec metal = bool_param(
        "specularReflection", false,
        "true: metal (the pure lobe tinted by `specularColor`); false: plastic (the lobe over the diffuse base)");
    static const MaterialType type{
        {"material", "phong", "energy-normalised Blinn–Phong", {color, specular_color, exponent, ior, metal}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_blinn_phong(p.colour_input(color), p.colour_input(specular_color),
                                                     static_cast<float>(p.number(exponent)),
                                                     static_cast<float>(p.number(ior)), p.flag(metal)));
        }};
    return type;
}

}  // namespace fiiray
