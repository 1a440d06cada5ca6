// A BSDF seen through a shading frame tilted at each point (normal and bump maps), as Mitsuba's
// normalmap and bumpmap do: directions are carried into the tilted frame for the nested BSDF,
// and a light direction on different sides of the two frames gets nothing.
#pragma once
#include "fiiray/bsdf.h"

namespace fiiray {

class PerturbedFrameBSDF : public BSDF {
public:
    explicit PerturbedFrameBSDF(BSDFPtr nested) : nested_(std::move(nested)) {}

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        Frame f = frame(ctx);
        Vec3 pwi = f.to_local(wi);
        if (!(wi.z * pwi.z > 0)) return {};
        return nested_->eval(nested_context(ctx, f), f.to_local(wo), pwi);
    }
    float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        Frame f = frame(ctx);
        Vec3 pwi = f.to_local(wi);
        if (!(wi.z * pwi.z > 0)) return 0;
        return nested_->pdf(nested_context(ctx, f), f.to_local(wo), pwi);
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc, Vec2 u) const override {
        Frame f = frame(ctx);
        std::optional<BSDFSample> s = nested_->sample(nested_context(ctx, f), f.to_local(wo), uc, u);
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

    // The frame around unit normal n with s along dp/du, t on dp/dv's side (local vectors).
    static Frame frame_around(const Vec3& n, const BSDFContext& ctx) {
        Vec3 dpdu = is_black(ctx.dpdu) ? Vec3(1, 0, 0) : ctx.dpdu;
        Vec3 dpdv = is_black(ctx.dpdv) ? Vec3(0, 1, 0) : ctx.dpdv;
        Vec3 s = dpdu - n * dot(n, dpdu);
        float len = length(s);
        s = len > 0 && std::isfinite(len) ? s / len : Frame(n).s;
        Vec3 t = cross(n, s);
        if (dot(t, dpdv) < 0) t = -t;
        return Frame(s, t, n);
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
