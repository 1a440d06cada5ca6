// Mixtures of two BSDFs, by a ratio (constant or textured: the original's TextureCombined) or by Fresnel reflectance at the outgoing direction.
// eval and pdf sum the non-delta parts; sampling picks one component by its weight. A sampled delta
// direction carries its component's weight and the probability of having picked it.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class Mix final : public BSDF {
public:
    Mix(BSDFPtr a, BSDFPtr b, FloatInput ratio, float ior)
        : a_(std::move(a)), b_(std::move(b)), ratio_(std::move(ratio)), ior_(ior) {}

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        float w = weight_a(ctx, wo);
        return a_->eval(ctx, wo, wi) * w + b_->eval(ctx, wo, wi) * (1 - w);
    }
    float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        float w = weight_a(ctx, wo);
        return a_->pdf(ctx, wo, wi) * w + b_->pdf(ctx, wo, wi) * (1 - w);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2 u) const override {
        float w = weight_a(ctx, wo);
        bool pick_a = uc < w;
        float p_pick = pick_a ? w : 1 - w;
        if (!(p_pick > 0)) return std::nullopt;
        float uc2 = std::min((pick_a ? uc : uc - w) / p_pick, 0x1.fffffep-1f);
        const BSDF& chosen = pick_a ? *a_ : *b_;
        std::optional<BSDFSample> s = chosen.sample(ctx, wo, uc2, u);
        if (!s) return std::nullopt;
        if (s->delta) {
            s->pdf *= p_pick;
            return s;
        }
        s->pdf = pdf(ctx, wo, s->wi);
        if (!(s->pdf > 0)) return std::nullopt;
        s->weight = eval(ctx, wo, s->wi) / s->pdf;
        return s;
    }
    bool is_delta() const override { return a_->is_delta() && b_->is_delta(); }
    bool has_delta() const override { return a_->has_delta() || b_->has_delta(); }
    bool needs_tangents() const override { return a_->needs_tangents() || b_->needs_tangents(); }

private:
    float weight_a(const BSDFContext& ctx, const Vec3& wo) const {
        return ior_ > 0 ? fresnel_dielectric(std::fabs(wo.z), ior_) : ratio_.eval(ctx.tex);
    }
    BSDFPtr a_, b_;
    FloatInput ratio_;
    float ior_;  // > 0: Fresnel-weighted mixture
};

}  // namespace

BSDFPtr make_mix(BSDFPtr a, BSDFPtr b, const FloatInput& ratio) {
    return std::make_shared<Mix>(std::move(a), std::move(b), ratio, 0.0f);
}
BSDFPtr make_fresnel_mix(BSDFPtr a, BSDFPtr b, float ior) {
    return std::make_shared<Mix>(std::move(a), std::move(b), 0.0f, ior);
}

const MaterialType& mix_material() {
    static const ParamSpec a = material_reference_param("a", "the material chosen with probability `ratio`");
    static const ParamSpec b = material_reference_param("b", "the material chosen otherwise");
    static const ParamSpec ratio = number_param("ratio", 0.5, 0.0, 1.0, "the weight of `a`").textured();
    static const MaterialType type{
        {"material", "mix", "`a` with probability `ratio`, else `b`", {a, b, ratio}},
        [](const ParamMap& p, const std::vector<Material>& earlier) {
            return reflector(make_mix(nested_bsdf(p, a, earlier), nested_bsdf(p, b, earlier),
                                             p.number_input(ratio)));
        }};
    return type;
}

const MaterialType& fresnel_mix_material() {
    static const ParamSpec a =
        material_reference_param("a", "the reflective material, weighted by the Fresnel reflectance");
    static const ParamSpec b = material_reference_param("b", "the material weighted by the rest");
    static const ParamSpec ior = ior_param("index of refraction of the Fresnel weight");
    static const MaterialType type{
        {"material", "fresnelMix", "`a` weighted by the Fresnel reflectance at the hit's angle, else `b`", {a, b, ior}},
        [](const ParamMap& p, const std::vector<Material>& earlier) {
            return reflector(make_fresnel_mix(nested_bsdf(p, a, earlier), nested_bsdf(p, b, earlier),
                                                     static_cast<float>(p.number(ior))));
        }};
    return type;
}

}  // namespace fiiray
