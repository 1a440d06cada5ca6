// Oren-Nayar rough diffuse reflection (the qualitative model of Oren & Nayar 1994):
// f = rho/pi (A + B max(0, cos(phi_i - phi_o)) sin(alpha) tan(beta)), cosine-weighted sampling.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "two_sided.h"

namespace fiiray {
namespace {

class OrenNayar final : public BSDF {
public:
    OrenNayar(SpectrumInput r, float sigma) : r_(std::move(r)) {
        float s2 = sigma * sigma;
        a_ = 1 - 0.5f * s2 / (s2 + 0.33f);
        b_ = 0.45f * s2 / (s2 + 0.09f);
    }
    Spectrum eval(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (wi.z <= 0 || wo.z <= 0) return {};
        return r_.eval(ctx.tex) * (kInvPi * factor(wo, wi) * wi.z);
    }
    float pdf(const BSDFContext&, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        return wo.z > 0 ? cosine_hemisphere_pdf(wi.z) : 0;
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float, Vec2 u) const override {
        if (wo.z == 0) return std::nullopt;
        Vec3 wi = sample_cosine_hemisphere(u);
        if (wi.z <= 0) return std::nullopt;
        float pdf = cosine_hemisphere_pdf(wi.z);
        Vec3 wo_up = wo;
        if (wo.z < 0) {
            wi.z = -wi.z;
            wo_up.z = -wo.z;
        }
        Vec3 wi_up = {wi.x, wi.y, std::fabs(wi.z)};
        return BSDFSample{wi, r_.eval(ctx.tex) * factor(wo_up, wi_up), pdf, false};
    }

private:
    float factor(const Vec3& wo, const Vec3& wi) const {
        float sin_i = std::sqrt(std::max(0.0f, 1 - wi.z * wi.z));
        float sin_o = std::sqrt(std::max(0.0f, 1 - wo.z * wo.z));
        float max_cos = 0;
        if (sin_i > 1e-4f && sin_o > 1e-4f) {
            // cos(phi_i - phi_o) from the projected directions.
            float d = (wi.x * wo.x + wi.y * wo.y) / (sin_i * sin_o);
            max_cos = std::max(0.0f, d);
        }
        // alpha = max(theta_i, theta_o), beta = min: sin(alpha) tan(beta) from the cosines.
        float sin_alpha, tan_beta;
        if (wi.z > wo.z) {
            sin_alpha = sin_o;
            tan_beta = sin_i / wi.z;
        } else {
            sin_alpha = sin_i;
            tan_beta = sin_o / wo.z;
        }
        return a_ + b_ * max_cos * sin_alpha * tan_beta;
    }
    SpectrumInput r_;
    float a_, b_;
};

}  // namespace

BSDFPtr make_oren_nayar(const SpectrumInput& reflectance, float sigma) {
    return std::make_shared<OrenNayar>(reflectance, sigma);
}

const MaterialType& oren_nayar_material() {
    static const ParamSpec color = reflectance_param("color", 0.8f, "reflectance").textured();
    static const ParamSpec sigma =
        number_param("sigma", 0.3, 0.0, 10.0, "standard deviation of the facets' slope angle, radians");
    static const MaterialType type{
        {"material", "orenNayar", "rough diffuse reflector (Oren–Nayar)", {color, sigma}},
        [](const ParamMap& p, const std::vector<Material>&) {
            return reflector(make_oren_nayar(p.colour_input(color), static_cast<float>(p.number(sigma))));
        }};
    return type;
}

}  // namespace fiiray
