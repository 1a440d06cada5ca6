// An emissive mesh instance. A point is chosen by choosing a triangle in proportion to its area
// and a uniform point on it, so its area density is 1 / (the mesh's area) everywhere; light
// paths leave it cosine-distributed.
#include <stdexcept>
#include "fiiray/distribution.h"
#include "fiiray/lights.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class AreaLight final : public Light {
public:
    AreaLight(const std::vector<EmitterTriangle>& triangles, Spectrum radiance, bool two_sided)
        : Light(LightType::Area), radiance_(radiance), two_sided_(two_sided) {
        std::vector<double> areas;
        areas.reserve(triangles.size());
        triangles_.reserve(triangles.size());
        double total = 0;
        for (const EmitterTriangle& t : triangles) {
            Vec3 c = cross(t.v1 - t.v0, t.v2 - t.v0);
            double area = 0.5 * double(length(c));
            triangles_.push_back({t.v0, t.v1, t.v2, normalize(c), t.error});
            areas.push_back(area);
            total += area;
        }
        if (!(total > 0)) throw std::invalid_argument("an emissive mesh has no area");
        area_ = float(total);
        distribution_ = Distribution1D(areas);
    }

    const char* name() const override { return "area"; }

    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU& u) const override {
        Vec3 p, n, error;
        sample_point(u, p, n, error);
        Vec3 d = p - ctx.p;
        float dist2 = length_squared(d);
        if (!(dist2 > 0)) return std::nullopt;
        Vec3 wi = d / std::sqrt(dist2);
        float cos_light = std::fabs(dot(n, wi));
        Spectrum l = radiance(n, -wi);
        if (is_black(l) || cos_light == 0) return std::nullopt;
        LightLiSample s;
        s.radiance = l;
        s.wi = wi;
        s.pdf = dist2 / (cos_light * area_);
        s.p = p;
        s.n = n;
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
        Vec3 p, n, error;
        sample_point(u_pos, p, n, error);
        if (two_sided_ && u_side < 0.5f) n = -n;
        Vec3 local = sample_cosine_hemisphere(u_dir);
        if (!(local.z > 0)) return std::nullopt;
        LightLeSample s;
        s.ray = spawn_ray(p, error, n, Frame(n).to_world(local));
        s.p = p;
        s.n = n;
        s.p_error = error;
        s.radiance = radiance_;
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
    size_t memory_bytes() const override { return triangles_.size() * (sizeof(Triangle) + sizeof(double)); }

private:
    struct Triangle {
        Vec3 v0, v1, v2, n, error;
    };

    void sample_point(const LightU& u, Vec3& p, Vec3& n, Vec3& error) const {
        const Triangle& t = triangles_[distribution_.sample_discrete(u.pick)];
        Vec2 b = sample_triangle(u.u);
        p = t.v0 * (1 - b.x - b.y) + t.v1 * b.x + t.v2 * b.y;
        error = interpolation_error(t.v0, t.v1, t.v2, b.x, b.y, t.error, t.error, t.error);
        n = t.n;
    }

    std::vector<Triangle> triangles_;
    Distribution1D distribution_;
    Spectrum radiance_;
    bool two_sided_;
    float area_ = 0;
};

}  // namespace

std::shared_ptr<Light> make_area_light(const std::vector<EmitterTriangle>& triangles, Spectrum radiance, bool two_sided) {
    return std::make_shared<AreaLight>(triangles, radiance, two_sided);
}

}  // namespace fiiray
