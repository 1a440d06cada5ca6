// An emissive triangle: area lights are the triangles of emissive mesh instances, one light
// each, so the light BVH can tell them apart (pbrt-v4 does the same). A point is uniform on the
// triangle; light paths leave it cosine-distributed. A masked emitter (a cut-out) emits at a
// sampled point in proportion to its opacity there: rays that hit it see it with that
// probability (Scene::opaque_at), so both ways of finding the light agree in expectation.
#include <stdexcept>
#include "fiiray/lights.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class TriangleLight final : public Light {
public:
    TriangleLight(const Vec3& v0, const Vec3& v1, const Vec3& v2, const Vec3& error, Spectrum radiance, bool two_sided,
                  std::shared_ptr<const EmitterMask> mask)
        : Light(LightType::Area), v0_(v0), v1_(v1), v2_(v2), error_(error), radiance_(radiance), two_sided_(two_sided),
          mask_(std::move(mask)) {
        Vec3 c = cross(v1 - v0, v2 - v0);
        area_ = 0.5f * length(c);
        if (!(area_ > 0)) throw std::invalid_argument("an emissive triangle has no area");
        n_ = normalize(c);
    }

    const char* name() const override { return "area"; }

    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU& u) const override {
        Vec3 p, error;
        float opacity = sample_point(u.u, p, error);
        Vec3 d = p - ctx.p;
        float dist2 = length_squared(d);
        if (!(dist2 > 0)) return std::nullopt;
        Vec3 wi = d / std::sqrt(dist2);
        float cos_light = std::fabs(dot(n_, wi));
        Spectrum l = radiance(n_, -wi) * opacity;
        if (is_black(l) || cos_light == 0) return std::nullopt;
        LightLiSample s;
        s.radiance = l;
        s.wi = wi;
        s.pdf = dist2 / (cos_light * area_);
        s.p = p;
        s.n = n_;
        s.p_error = error;
        return s;
    }

    float pdf_li(const LightSampleContext& ctx, const Vec3& wi, const Vec3& p, const Vec3& n) const override {
        float cos_light = std::fabs(dot(n, wi));
        return cos_light > 0 ? length_squared(p - ctx.p) / (cos_light * area_) : 0.0f;
    }

    Spectrum radiance(const Vec3& n, const Vec3& w) const override {
        return (two_sided_ || dot(n, w) > 0) ? radiance_ : Spectrum();
    }

    std::optional<LightLeSample> sample_le(const LightU& u_pos, Vec2 u_dir, float u_side) const override {
        Vec3 p, error;
        float opacity = sample_point(u_pos.u, p, error);
        if (!(opacity > 0)) return std::nullopt;
        Vec3 n = (two_sided_ && u_side < 0.5f) ? -n_ : n_;
        Vec3 local = sample_cosine_hemisphere(u_dir);
        if (!(local.z > 0)) return std::nullopt;
        LightLeSample s;
        s.ray = spawn_ray(p, error, n, Frame(n).to_world(local));
        s.p = p;
        s.n = n;
        s.p_error = error;
        s.radiance = radiance_ * opacity;
        s.pdf_pos = 1 / area_;
        s.pdf_dir = cosine_hemisphere_pdf(local.z) * (two_sided_ ? 0.5f : 1.0f);
        return s;
    }

    void pdf_le(const Vec3&, const Vec3& n, const Vec3& d, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = 1 / area_;
        float c = dot(n, d);
        pdf_dir = two_sided_ ? 0.5f * std::fabs(c) * kInvPi : std::max(c, 0.0f) * kInvPi;
    }

    float power() const override { return kPi * area_ * luminance(radiance_) * (two_sided_ ? 2.0f : 1.0f); }

    std::optional<LightBounds> bounds() const override {
        LightBounds b;
        b.box.extend(v0_);
        b.box.extend(v1_);
        b.box.extend(v2_);
        b.phi = power();
        b.w = n_;
        b.cos_theta_o = 1;
        b.cos_theta_e = 0;  // a cosine lobe: emits up to the horizon
        b.two_sided = two_sided_;
        return b;
    }

    size_t memory_bytes() const override { return sizeof(TriangleLight) + (mask_ ? sizeof(EmitterMask) : 0); }

private:
    // A uniform point and its position error; returns the mask's opacity there (1 unmasked).
    float sample_point(Vec2 u, Vec3& p, Vec3& error) const {
        Vec2 b = sample_triangle(u);
        p = v0_ * (1 - b.x - b.y) + v1_ * b.x + v2_ * b.y;
        error = interpolation_error(v0_, v1_, v2_, b.x, b.y, error_, error_, error_);
        if (!mask_) return 1;
        float b0 = 1 - b.x - b.y;
        const EmitterMask& m = *mask_;
        TextureEvalContext ctx{m.uv[0] * b0 + m.uv[1] * b.x + m.uv[2] * b.y, 0, 0,
                               m.p_object[0] * b0 + m.p_object[1] * b.x + m.p_object[2] * b.y};
        return std::clamp(m.opacity.eval(ctx), 0.0f, 1.0f);
    }

    Vec3 v0_, v1_, v2_, n_, error_;
    Spectrum radiance_;
    bool two_sided_;
    std::shared_ptr<const EmitterMask> mask_;  // only for cut-out emitters
    float area_ = 0;
};

}  // namespace

std::shared_ptr<Light> make_triangle_light(const Vec3& v0, const Vec3& v1, const Vec3& v2, const Vec3& error,
                                           Spectrum radiance, bool two_sided, std::shared_ptr<const EmitterMask> mask) {
    return std::make_shared<TriangleLight>(v0, v1, v2, error, radiance, two_sided, std::move(mask));
}

}  // namespace fiiray
