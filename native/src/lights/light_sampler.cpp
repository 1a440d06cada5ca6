#include <algorithm>
#include "fiiray/light.h"
#include "fiiray/sampling.h"

namespace fiiray {

LightSampler::LightSampler(std::vector<AreaLight> lights, std::vector<Triangle> triangles)
    : lights_(std::move(lights)), triangles_(std::move(triangles)) {
    // Power of a triangle: area * luminance * (pi per side); the constant pi cancels.
    std::vector<double> power(triangles_.size());
    double total = 0;
    for (size_t i = 0; i < triangles_.size(); ++i) {
        const Triangle& t = triangles_[i];
        const AreaLight& l = lights_[t.light];
        double area = 0.5 * length(cross(t.v1 - t.v0, t.v2 - t.v0));
        power[i] = area * std::max(luminance(l.radiance), 1e-12f) * (l.two_sided ? 2 : 1);
        total += power[i];
    }
    cdf_.resize(triangles_.size());
    double acc = 0;
    for (size_t i = 0; i < triangles_.size(); ++i) {
        acc += power[i];
        cdf_[i] = static_cast<float>(acc / total);
    }
    if (!cdf_.empty()) cdf_.back() = 1.0f;
    for (AreaLight& l : lights_)
        l.pdf_area = static_cast<float>(std::max(luminance(l.radiance), 1e-12f) * (l.two_sided ? 2 : 1) / total);
}

LightSample LightSampler::sample(float u_pick, Vec2 u_point) const {
    size_t i = std::upper_bound(cdf_.begin(), cdf_.end(), u_pick) - cdf_.begin();
    i = std::min(i, cdf_.size() - 1);
    const Triangle& t = triangles_[i];
    Vec2 b = sample_triangle(u_point);
    LightSample s;
    s.p = t.v0 * (1 - b.x - b.y) + t.v1 * b.x + t.v2 * b.y;
    s.p_error = interpolation_error(t.v0, t.v1, t.v2, b.x, b.y, t.error, t.error, t.error);
    s.n = normalize(cross(t.v1 - t.v0, t.v2 - t.v0));
    s.light = t.light;
    s.radiance = lights_[t.light].radiance;
    s.pdf_area = lights_[t.light].pdf_area;
    return s;
}

}  // namespace fiiray
