// A BSDF seen through a shading frame tilted at each point (normal and bump maps), as Mitsuba's
// normalmap and bumpmap do: directions are carried into the tilted frame for the nested BSDF,
// and a light or view direction on different sides of the two frames gets nothing (Mitsuba's
// one-sided BSDFs are black when the view falls below the tilted surface; fiiRay's two-sided
// ones would otherwise light it from behind).
#pragma once
#include "fiiray/bsdf.h"

namespace fiiray {

class PerturbedFrameBSDF : public BSDF {
public:
    explicit PerturbedFrameBSDF(BSDFPtr nested) : nested_(std::move(nested)) {}

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        Frame f = frame(ctx);
        Vec3 pwi = f.to_local(wi), pwo = f.to_local(wo);
        if (!(wi.z * pwi.z > 0) || !(wo.z * pwo.z > 0)) return {};
        return nested_->eval(nested_context(ctx, f), pwo, pwi);
    }
    float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        Frame f = frame(ctx);
        Vec3 pwi = f.to_local(wi), pwo = f.to_local(wo);
        if (!(wi.z * pwi.z > 0) || !(wo.z * pwo.z > 0)) return 0;
        return nested_->pdf(nested_context(ctx, f), pwo, pwi);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2 u) const override {
        Frame f = frame(ctx);
        Vec3 pwo = f.to_local(wo);
        if (!(wo.z * pwo.z > 0)) return std::nullopt;
        std::optional<BSDFSample> s = nested_->sample(nested_context(ctx, f), pwo, uc, u);
        if (!s) return std::nullopt;
        Vec3 wi = f.to_world(s->wi);
        if (!(wi.z * s->wi.z > 0)) return std::nullopt;
        s->wi = wi;
        return s;
    }
    bool is_delta() const override { return nested_->is_delta(); }
    bool has_delta() const override { return nested_->has_delta(); }
    bool needs_tangents() const override { return true; }

protected:
    // The tilted frame at this point, in the local shading frame.
    virtual Frame frame(const BSDFContext& ctx) const = 0;

    // The frame around unit normal n with s along dp/du and t = n x s (local vectors), as the
    // shading frame itself is built.
    static Frame frame_around(const Vec3& n, const BSDFContext& ctx) {
        Vec3 dpdu = is_black(ctx.dpdu) ? Vec3(1, 0, 0) : ctx.dpdu;
        Vec3 s = dpdu - n * dot(n, dpdu);
        float len = length(s);
        s = len > 0 && std::isfinite(len) ? s / len : Frame(n).s;
        return Frame(s, cross(n, s), n);
    }

private:
    static BSDFContext nested_context(const BSDFContext& ctx, const Frame& f) {
        BSDFContext c = ctx;
        c.dpdu = f.to_local(ctx.dpdu);
        c.dpdv = f.to_local(ctx.dpdv);
        return c;
    }
    BSDFPtr nested_;
};

}  // namespace fiiray
