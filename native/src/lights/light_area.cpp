// An emissive triangle: area lights are the triangles of emissive mesh instances, one light
// each, so the light BVH can tell them apart (pbrt-v4 does the same). A point is uniform on the
// triangle; light paths leave it cosine-distributed. A textured emitter looks its radiance up at
// the point (a hit finds its barycentrics from the point itself, so integrators pass no uvs); a
// masked emitter (a cut-out) emits at a sampled point in proportion to its opacity there: rays
// that hit it see it with that probability (Scene::opaque_at), so both ways of finding the
// light agree in expectation.
#include <stdexcept>
#include "fiiray/lights.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class TriangleLight final : public Light {
public:
    TriangleLight(const Vec3& v0, const Vec3& v1, const Vec3& v2, const Vec3& error, SpectrumInput radiance,
                  bool two_sided, std::shared_ptr<const EmitterSurface> surface)
        : Light(LightType::Area), v0_(v0), v1_(v1), v2_(v2), error_(error), radiance_(std::move(radiance)),
          two_sided_(two_sided), surface_(std::move(surface)) {
        Vec3 e1 = v1 - v0, e2 = v2 - v0, c = cross(e1, e2);
        area_ = 0.5f * length(c);
        if (!(area_ > 0)) throw std::invalid_argument("an emissive triangle has no area");
        n_ = normalize(c);
        if (!radiance_.is_constant() && !surface_)
            throw std::invalid_argument("a textured emissive triangle needs its surface (uvs) to look the texture up");
        // The Gram matrix's inverse turns a point of the plane into barycentrics.
        float d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2), inv = 1 / (d00 * d11 - d01 * d01);
        gram_inv_[0] = d11 * inv, gram_inv_[1] = -d01 * inv, gram_inv_[2] = d00 * inv;
        mean_radiance_ = estimate_mean_radiance();
    }

    const char* name() const override { return "area"; }

    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU& u) const override {
        Vec3 p, error;
        Spectrum emitted = sample_point(u.u, p, error);
        Vec3 d = p - ctx.p;
        float dist2 = length_squared(d);
        if (!(dist2 > 0)) return std::nullopt;
        Vec3 wi = d / std::sqrt(dist2);
        float cos_light = std::fabs(dot(n_, wi));
        Spectrum l = faces(-wi) ? emitted : Spectrum();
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

    Spectrum radiance(const Vec3& p, const Vec3& n, const Vec3& w) const override {
        if (!(two_sided_ || dot(n, w) > 0)) return {};
        if (radiance_.is_constant()) return radiance_.eval({});
        Vec3 d = p - v0_;
        float d20 = dot(d, v1_ - v0_), d21 = dot(d, v2_ - v0_);
        float b1 = gram_inv_[0] * d20 + gram_inv_[1] * d21, b2 = gram_inv_[1] * d20 + gram_inv_[2] * d21;
        return radiance_.eval(lookup(b1, b2));
    }

    std::optional<LightLeSample> sample_le(const LightU& u_pos, Vec2 u_dir, float u_side) const override {
        Vec3 p, error;
        Spectrum emitted = sample_point(u_pos.u, p, error);
        if (is_black(emitted)) return std::nullopt;
        Vec3 n = (two_sided_ && u_side < 0.5f) ? -n_ : n_;
        Vec3 local = sample_cosine_hemisphere(u_dir);
        if (!(local.z > 0)) return std::nullopt;
        LightLeSample s;
        s.ray = spawn_ray(p, error, n, Frame(n).to_world(local));
        s.p = p;
        s.n = n;
        s.p_error = error;
        s.radiance = emitted;
        s.pdf_pos = 1 / area_;
        s.pdf_dir = cosine_hemisphere_pdf(local.z) * (two_sided_ ? 0.5f : 1.0f);
        return s;
    }

    void pdf_le(const Vec3&, const Vec3& n, const Vec3& d, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = 1 / area_;
        float c = dot(n, d);
        pdf_dir = two_sided_ ? 0.5f * std::fabs(c) * kInvPi : std::max(c, 0.0f) * kInvPi;
    }

    // For choosing lights only (any positive estimate keeps the estimators unbiased).
    float power() const override { return kPi * area_ * luminance(mean_radiance_) * (two_sided_ ? 2.0f : 1.0f); }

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

    size_t memory_bytes() const override { return sizeof(TriangleLight) + (surface_ ? sizeof(EmitterSurface) : 0); }

private:
    bool faces(const Vec3& w) const { return two_sided_ || dot(n_, w) > 0; }

    TextureEvalContext lookup(float b1, float b2) const {
        const EmitterSurface& m = *surface_;
        float b0 = 1 - b1 - b2;
        return {m.uv[0] * b0 + m.uv[1] * b1 + m.uv[2] * b2, 0, 0, m.p_object[0] * b0 + m.p_object[1] * b1 + m.p_object[2] * b2};
    }

    // A uniform point and its position error; returns the radiance there times the cut-out's
    // opacity (the radiance alone for an opaque emitter).
    Spectrum sample_point(Vec2 u, Vec3& p, Vec3& error) const {
        Vec2 b = sample_triangle(u);
        p = v0_ * (1 - b.x - b.y) + v1_ * b.x + v2_ * b.y;
        error = interpolation_error(v0_, v1_, v2_, b.x, b.y, error_, error_, error_);
        if (!surface_) return radiance_.eval({});
        TextureEvalContext ctx = lookup(b.x, b.y);
        return radiance_.eval(ctx) * std::clamp(surface_->opacity.eval(ctx), 0.0f, 1.0f);
    }

    // The texture's mean over the triangle, from a fixed stratified set of points; kept above a
    // share of its largest value so that no part that emits is left unchosen.
    Spectrum estimate_mean_radiance() const {
        if (radiance_.is_constant()) return radiance_.eval({});
        constexpr int kSide = 4;
        Spectrum sum;
        for (int i = 0; i < kSide; ++i)
            for (int j = 0; j < kSide; ++j) {
                Vec2 b = sample_triangle({(i + 0.5f) / kSide, (j + 0.5f) / kSide});
                sum += radiance_.eval(lookup(b.x, b.y));
            }
        return vmax(sum / float(kSide * kSide), radiance_.max_value() * 1e-3f);
    }

    Vec3 v0_, v1_, v2_, n_, error_;
    SpectrumInput radiance_;
    bool two_sided_;
    std::shared_ptr<const EmitterSurface> surface_;  // only for textured or cut-out emitters
    float area_ = 0;
    float gram_inv_[3] = {0, 0, 0};  // (00, 01, 11) of the inverse Gram matrix of the edges
    Spectrum mean_radiance_;
};

}  // namespace

std::shared_ptr<Light> make_triangle_light(const Vec3& v0, const Vec3& v1, const Vec3& v2, const Vec3& error,
                                           SpectrumInput radiance, bool two_sided,
                                           std::shared_ptr<const EmitterSurface> surface) {
    return std::make_shared<TriangleLight>(v0, v1, v2, error, std::move(radiance), two_sided, std::move(surface));
}

}  // namespace fiiray
