// Area lights: every instance whose material emits. One light is picked in proportion to its
// power and one of its triangles in proportion to its area — folded into one distribution over
// all emitting triangles, so the area density of a point depends only on which light it is on.
#pragma once
#include <vector>
#include "fiiray/ray.h"
#include "fiiray/vec.h"

namespace fiiray {

struct AreaLight {
    Spectrum radiance;
    bool two_sided;
    float pdf_area;  // density per unit area of sampling a point on this light
};

struct LightSample {
    Vec3 p, n;     // point and its (front-side) geometric normal
    Vec3 p_error;  // absolute error bound of p
    Spectrum radiance;
    float pdf_area;
    int light;
};

// A ray leaving a light, for paths that start on lights.
struct EmissionSample {
    Ray ray;
    Vec3 p, n, p_error;  // n: the normal on the side the ray leaves through
    Spectrum radiance;
    float pdf_area;  // of the point
    float pdf_dir;   // solid-angle density of the direction
    int light;
};

class LightSampler {
public:
    struct Triangle {
        Vec3 v0, v1, v2;
        Vec3 error;  // bound on the vertices' error (from the instance transform)
        int light;
    };
    LightSampler() = default;
    LightSampler(std::vector<AreaLight> lights, const std::vector<Triangle>& triangles);

    bool empty() const { return lights_.empty(); }
    size_t size() const { return lights_.size(); }
    const AreaLight& light(int i) const { return lights_[i]; }
    // u_pick in [0, 1) with double resolution, so a million triangles are still picked exactly
    // in proportion to their power.
    LightSample sample(double u_pick, Vec2 u_point) const;
    // A point as sample() picks it and a cosine-distributed direction from it (u_side picks the
    // side of a two-sided emitter).
    EmissionSample sample_emission(double u_pick, Vec2 u_point, Vec2 u_dir, float u_side) const;
    // Radiance leaving a light point toward `w` (zero behind a one-sided emitter).
    static Spectrum emitted(const AreaLight& l, const Vec3& n, const Vec3& w) {
        return (l.two_sided || dot(n, w) > 0) ? l.radiance : Spectrum();
    }
    // Converts an area density at a point seen at distance^2 `dist2` under |cos| `cos_light`
    // into a solid-angle density at the viewer.
    static float solid_angle_pdf(float pdf_area, float dist2, float cos_light) {
        return cos_light > 0 ? pdf_area * dist2 / cos_light : 0.0f;
    }

private:
    struct StoredTriangle {
        Vec3 v0, v1, v2, n, error;
        int light;
    };
    std::vector<AreaLight> lights_;
    std::vector<StoredTriangle> triangles_;
    std::vector<double> cdf_;  // over triangles, by power
};

// Two uniform floats combined into one uniform double with 48 bits of resolution.
inline double fine_uniform(Vec2 u) { return double(u.x) + double(u.y) * 0x1p-24; }

}  // namespace fiiray
