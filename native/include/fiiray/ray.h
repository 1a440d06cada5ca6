// Rays and the robust offset of spawned ray origins.
#pragma once
#include <bit>
#include "fiiray/vec.h"

namespace fiiray {

struct Ray {
    Vec3 o, d;
    float tmax = kInf;
};

// Moves a surface point off its surface along the geometric normal by a few ulps of its own
// magnitude, so the offset is scale-invariant (after Waechter & Binder, Ray Tracing Gems ch. 6).
// Near the origin, where ulps vanish, a small absolute offset takes over.
inline Vec3 offset_ray_origin(const Vec3& p, const Vec3& ng, const Vec3& dir) {
    constexpr float kOrigin = 1.0f / 32.0f;
    constexpr float kFloatScale = 1.0f / 65536.0f;
    constexpr float kIntScale = 256.0f;
    Vec3 n = dot(ng, dir) < 0 ? -ng : ng;
    Vec3 out;
    for (int i = 0; i < 3; ++i) {
        int of = static_cast<int>(kIntScale * n[i]);
        int bits = std::bit_cast<int>(p[i]);
        float moved = std::bit_cast<float>(bits + ((p[i] < 0) ? -of : of));
        out[i] = std::fabs(p[i]) < kOrigin ? p[i] + kFloatScale * n[i] : moved;
    }
    return out;
}

inline Ray spawn_ray(const Vec3& p, const Vec3& ng, const Vec3& dir) {
    return {offset_ray_origin(p, ng, dir), dir, kInf};
}

// A shadow ray between two surface points, both ends offset, stopping just short of the target.
inline Ray spawn_ray_to(const Vec3& p, const Vec3& ng, const Vec3& target, const Vec3& target_ng) {
    Vec3 d0 = target - p;
    Vec3 o = offset_ray_origin(p, ng, d0);
    Vec3 t = offset_ray_origin(target, target_ng, o - target);
    Vec3 d = t - o;
    return {o, d, 1.0f - 1e-4f};
}

}  // namespace fiiray
