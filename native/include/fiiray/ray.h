// Rays, floating-point error bounds, and the robust offset of spawned ray origins.
#pragma once
#include <cmath>
#include "fiiray/vec.h"

namespace fiiray {

struct Ray {
    Vec3 o, d;
    float tmax = kInf;
};

// Error bound of a point interpolated from three vertices, b0 a + b1 b + b2 c, given each
// vertex's own absolute error.
inline Vec3 interpolation_error(const Vec3& a, const Vec3& b, const Vec3& c, float b1, float b2, const Vec3& ea,
                                const Vec3& eb, const Vec3& ec) {
    float b0 = 1 - b1 - b2;
    Vec3 sum = vabs(a * b0) + vabs(b * b1) + vabs(c * b2);
    Vec3 carried = ea * std::fabs(b0) + eb * std::fabs(b1) + ec * std::fabs(b2);
    return sum * gamma_bound(7) + carried * (1 + gamma_bound(7));
}

// Moves a surface point with absolute error bound `error` off its surface, along the geometric
// normal to the side `dir` leaves through, by just more than the error bound (pbrt-v4's method):
// the spawned ray then cannot start behind the surface it leaves.
inline Vec3 offset_ray_origin(const Vec3& p, const Vec3& error, const Vec3& ng, const Vec3& dir) {
    float d = dot(vabs(ng), error);
    Vec3 offset = ng * d;
    if (dot(dir, ng) < 0) offset = -offset;
    Vec3 po = p + offset;
    for (int i = 0; i < 3; ++i) {
        if (offset[i] > 0) po[i] = std::nextafter(po[i], kInf);
        else if (offset[i] < 0) po[i] = std::nextafter(po[i], -kInf);
    }
    return po;
}

inline Ray spawn_ray(const Vec3& p, const Vec3& error, const Vec3& ng, const Vec3& dir) {
    return {offset_ray_origin(p, error, ng, dir), dir, kInf};
}

// A shadow ray between two surface points, both ends offset, stopping just short of the target.
inline Ray spawn_ray_to(const Vec3& p, const Vec3& error, const Vec3& ng, const Vec3& target,
                        const Vec3& target_error, const Vec3& target_ng) {
    Vec3 o = offset_ray_origin(p, error, ng, target - p);
    Vec3 t = offset_ray_origin(target, target_error, target_ng, o - target);
    return {o, t - o, 1.0f - 1e-4f};
}

}  // namespace fiiray
