#include "fiiray/light_bounds.h"

namespace fiiray {
namespace {



float safe_sqrt(float x) { return std::sqrt(std::max(x, 0.0f)); }

// cos(max(0, a - b)) from the cosines and sines of a and b.
float cos_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
    if (cos_a > cos_b) return 1;  // a < b
    return cos_a * cos_b + sin_a * sin_b;
}
float sin_sub_clamped(float sin_a, float cos_a, float sin_b, float cos_b) {
    if (cos_a > cos_b) return 0;
    return sin_a * cos_b - cos_a * sin_b;
}

}  // namespace

float LightBounds::importance(const Vec3& p, const Vec3& n) const {
    Vec3 pc = box.center();
    float d2 = length_squared(p - pc);
    // Points inside or near the box must not get an infinite importance.
    d2 = std::max(d2, 0.5f * length(box.diagonal()));
    d2 = std::max(d2, 1e-12f);
    Vec3 wi = p - pc;
    float len = length(wi);
    wi = len > 0 ? wi / len : Vec3(0, 0, 1);

    float cos_w = dot(w, wi);
    if (two_sided) cos_w = std::fabs(cos_w);
    float sin_w = safe_sqrt(1 - cos_w * cos_w);

    // The angle the box subtends from p: its bounding sphere's (everything, from inside it).
    float radius = 0.5f * length(box.diagonal());
    float cos_b = -1, sin_b = 0;
    if (len > radius) {
        float sin_b2 = radius * radius / (len * len);
        cos_b = safe_sqrt(1 - sin_b2);
        sin_b = std::sqrt(sin_b2);
    }

    // theta' = max(0, theta_w - theta_o - theta_b).
    float sin_o = safe_sqrt(1 - cos_theta_o * cos_theta_o);
    float cos_x = cos_sub_clamped(sin_w, cos_w, sin_o, cos_theta_o);
    float sin_x = sin_sub_clamped(sin_w, cos_w, sin_o, cos_theta_o);
    float cos_p = cos_sub_clamped(sin_x, cos_x, sin_b, cos_b);
    if (cos_p <= cos_theta_e) return 0;

    float result = phi * cos_p / d2;
    if (!is_black(n)) {
        // The receiving surface's cosine, bounded by the box's extent too.
        float cos_i = std::fabs(dot(wi, n)) / std::max(length(n), 1e-20f);
        float sin_i = safe_sqrt(1 - cos_i * cos_i);
        result *= cos_sub_clamped(sin_i, cos_i, sin_b, cos_b);
    }
    return std::max(result, 0.0f);
}

DirectionCone union_cones(const DirectionCone& a, const DirectionCone& b) {
    if (a.theta == b.theta && a.w.x == b.w.x && a.w.y == b.w.y && a.w.z == b.w.z) return a;
    float theta_d = approximate_acos(dot(a.w, b.w)) + kAcosError;
    if (std::min(theta_d + b.theta, kPi) <= a.theta) return a;
    if (std::min(theta_d + a.theta, kPi) <= b.theta) return b;
    float theta_o = 0.5f * (a.theta + theta_d + b.theta) + kAcosError;
    if (theta_o >= kPi) return {a.w, kPi};
    Vec3 axis = cross(a.w, b.w);
    float axis_len = length(axis);
    if (!(axis_len > 1e-7f)) return {a.w, kPi};
    axis = axis / axis_len;
    // Rotate a.w toward b.w by theta_o - a.theta about the axis (Rodrigues; a.w is
    // perpendicular to it).
    float theta_r = theta_o - a.theta;
    return {normalize(a.w * std::cos(theta_r) + cross(axis, a.w) * std::sin(theta_r)), theta_o};
}

LightBounds union_bounds(const LightBounds& a, const LightBounds& b) {
    if (a.phi == 0) return b;
    if (b.phi == 0) return a;
    LightBounds u;
    u.box = a.box;
    u.box.extend(b.box);
    u.phi = a.phi + b.phi;
    u.two_sided = a.two_sided || b.two_sided;
    u.cos_theta_e = std::min(a.cos_theta_e, b.cos_theta_e);
    if (a.cos_theta_o == b.cos_theta_o && a.w.x == b.w.x && a.w.y == b.w.y && a.w.z == b.w.z) {
        u.w = a.w;
        u.cos_theta_o = a.cos_theta_o;
        return u;
    }
    // Angles widened by their approximation's error, so the united cone is never too narrow.
    auto cone = [](const LightBounds& l) { return DirectionCone{l.w, approximate_acos(l.cos_theta_o) + kAcosError}; };
    DirectionCone c = union_cones(cone(a), cone(b));
    u.w = c.w;
    u.cos_theta_o = c.theta >= kPi ? -1.0f : std::cos(c.theta);
    return u;
}

float orientation_measure(float theta_o, float theta_e) {
    float theta_w = std::min(theta_o + theta_e, kPi);
    float sin_o = std::sin(theta_o), cos_o = std::cos(theta_o);
    return 2 * kPi * (1 - cos_o) +
           kPi / 2 * (2 * theta_w * sin_o - std::cos(theta_o - 2 * theta_w) - 2 * theta_o * sin_o + cos_o);
}

float orientation_measure(const LightBounds& b) {
    return orientation_measure(approximate_acos(b.cos_theta_o), approximate_acos(b.cos_theta_e));
}

}  // namespace fiiray
