#include <algorithm>
#include "fiiray/light.h"
#include "fiiray/sampling.h"

namespace fiiray {

LightSampler::LightSampler(std::vector<AreaLight> lights, const std::vector<Triangle>& triangles)
    : lights_(std::move(lights)) {
    // Power of a triangle: area * luminance * (pi per side); the constant pi cancels.
    auto weight = [](const AreaLight& l) { return double(std::max(luminance(l.radiance), 1e-12f)) * (l.two_sided ? 2 : 1); };
    triangles_.reserve(triangles.size());
    cdf_.resize(triangles.size());
    double total = 0;
    for (size_t i = 0; i < triangles.size(); ++i) {
        const Triangle& t = triangles[i];
        Vec3 c = cross(t.v1 - t.v0, t.v2 - t.v0);
        triangles_.push_back({t.v0, t.v1, t.v2, normalize(c), t.error, t.light});
        total += 0.5 * double(length(c)) * weight(lights_[t.light]);
        cdf_[i] = total;
    }
    for (double& c : cdf_) c /= total;
    if (!cdf_.empty()) cdf_.back() = 1.0;
    for (AreaLight& l : lights_) l.pdf_area = static_cast<float>(weight(l) / total);
}

LightSample LightSampler::sample(double u_pick, Vec2 u_point) const {
    size_t i = std::upper_bound(cdf_.begin(), cdf_.end(), u_pick) - cdf_.begin();
    const StoredTriangle& t = triangles_[std::min(i, cdf_.size() - 1)];
    Vec2 b = sample_triangle(u_point);
    LightSample s;
    s.p = t.v0 * (1 - b.x - b.y) + t.v1 * b.x + t.v2 * b.y;
    s.p_error = interpolation_error(t.v0, t.v1, t.v2, b.x, b.y, t.error, t.error, t.error);
    s.n = t.n;
    s.light = t.light;
    s.radiance = lights_[t.light].radiance;
    s.pdf_area = lights_[t.light].pdf_area;
    return s;
}

}  // namespace fiiray
