// Warps from uniform numbers to directions and points, and the MIS heuristic.
#pragma once
#include <cmath>
#include "fiiray/vec.h"

namespace fiiray {

inline Vec2 sample_concentric_disk(Vec2 u) {
    float x = 2 * u.x - 1, y = 2 * u.y - 1;
    if (x == 0 && y == 0) return {0, 0};
    float r, phi;
    if (std::fabs(x) > std::fabs(y)) {
        r = x;
        phi = (kPi / 4) * (y / x);
    } else {
        r = y;
        phi = (kPi / 2) - (kPi / 4) * (x / y);
    }
    return {r * std::cos(phi), r * std::sin(phi)};
}

inline Vec3 sample_cosine_hemisphere(Vec2 u) {
    Vec2 d = sample_concentric_disk(u);
    float z = std::sqrt(std::max(0.0f, 1 - d.x * d.x - d.y * d.y));
    return {d.x, d.y, z};
}

inline float cosine_hemisphere_pdf(float cos_theta) { return std::max(cos_theta, 0.0f) * kInvPi; }

// Uniform point on a triangle as barycentrics (b1, b2) of vertices 1 and 2.
inline Vec2 sample_triangle(Vec2 u) {
    float su = std::sqrt(u.x);
    return {u.y * su, 1 - su};
}

inline float power_heuristic(float pdf_a, float pdf_b) {
    float a = pdf_a * pdf_a, b = pdf_b * pdf_b;
    if (std::isinf(a)) return 1;
    return a + b > 0 ? a / (a + b) : 0;
}

// Unpolarised Fresnel reflectance of a dielectric interface. cos_i is signed: negative means the
// incident direction is inside (below the normal) and the relative ior is inverted.
inline float fresnel_dielectric(float cos_i, float eta) {
    if (cos_i < 0) {
        eta = 1 / eta;
        cos_i = -cos_i;
    }
    cos_i = std::min(cos_i, 1.0f);
    float sin2_t = (1 - cos_i * cos_i) / (eta * eta);
    if (sin2_t >= 1) return 1;
    float cos_t = std::sqrt(1 - sin2_t);
    float r_par = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5f * (r_par * r_par + r_perp * r_perp);
}

inline Vec3 reflect(const Vec3& w, const Vec3& n) { return -w + n * (2 * dot(w, n)); }

}  // namespace fiiray

namespace fiiray {

inline Vec3 sample_uniform_sphere(Vec2 u) {
    float z = 1 - 2 * u.x;
    float r = std::sqrt(std::max(0.0f, 1 - z * z));
    float phi = 2 * kPi * u.y;
    return {r * std::cos(phi), r * std::sin(phi), z};
}
inline float uniform_sphere_pdf() { return 1 / (4 * kPi); }

// Uniform direction in the cone of directions within angle acos(cos_max) of +z.
inline Vec3 sample_uniform_cone(Vec2 u, float cos_max) {
    float cos_t = (1 - u.x) + u.x * cos_max;
    float sin_t = std::sqrt(std::max(0.0f, 1 - cos_t * cos_t));
    float phi = 2 * kPi * u.y;
    return {sin_t * std::cos(phi), sin_t * std::sin(phi), cos_t};
}
inline float uniform_cone_pdf(float cos_max) { return 1 / (2 * kPi * (1 - cos_max)); }

}  // namespace fiiray
