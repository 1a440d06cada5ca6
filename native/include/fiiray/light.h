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
    float area;      // world-space area of all its triangles
    float pdf_area;  // density per unit area of sampling a point on this light
};

struct LightSample {
    Vec3 p, n;     // point and its (front-side) geometric normal
    Vec3 p_error;  // absolute error bound of p
    Spectrum radiance;
    float pdf_area;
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
    LightSampler(std::vector<AreaLight> lights, std::vector<Triangle> triangles);

    bool empty() const { return lights_.empty(); }
    size_t size() const { return lights_.size(); }
    const AreaLight& light(int i) const { return lights_[i]; }
    LightSample sample(float u_pick, Vec2 u_point) const;
    // Radiance leaving a light point toward `w` (zero behind a one-sided emitter).
    static Spectrum emitted(const AreaLight& l, const Vec3& n, const Vec3& w) {
        return (l.two_sided || dot(n, w) > 0) ? l.radiance : Spectrum();
    }

private:
    std::vector<AreaLight> lights_;
    std::vector<Triangle> triangles_;
    std::vector<float> cdf_;  // over triangles, by power
};

}  // namespace fiiray
