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

EmissionSample LightSampler::sample_emission(double u_pick, Vec2 u_point, Vec2 u_dir, float u_side) const {
    LightSample s = sample(u_pick, u_point);
    const AreaLight& light = lights_[s.light];
    EmissionSample e;
    e.p = s.p;
    e.p_error = s.p_error;
    e.n = (light.two_sided && u_side < 0.5f) ? -s.n : s.n;
    Vec3 local = sample_cosine_hemisphere(u_dir);
    Vec3 dir = Frame(e.n).to_world(local);
    e.ray = spawn_ray(e.p, e.p_error, e.n, dir);
    e.radiance = light.radiance;
    e.pdf_area = s.pdf_area;
    e.light = s.light;
    e.pdf_dir = cosine_hemisphere_pdf(local.z) * (light.two_sided ? 0.5f : 1.0f);
    return e;
}

}  // namespace fiiray
