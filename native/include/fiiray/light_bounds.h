// Bounds on where a light is and where it emits, for the light BVH (Conty Estevez & Kulla 2018,
// as pbrt-v4 shapes it): a box, the total power, and a cone of emission (every emitting normal
// lies within theta_o of axis w, and emits within theta_e beyond its normal).
#pragma once
#include <algorithm>
#include <cmath>
#include "fiiray/vec.h"

namespace fiiray {

struct LightBounds {
    Bounds3 box;
    float phi = 0;          // power
    Vec3 w{0, 0, 1};        // emission axis
    float cos_theta_o = 1;  // spread of the emitting normals about w
    float cos_theta_e = 0;  // spread of the emission about each normal (0: a hemisphere)
    bool two_sided = false;

    // An estimate of the light's contribution at p (on a surface of normal n, or zero) that is
    // zero only where the light cannot contribute at all.
    float importance(const Vec3& p, const Vec3& n) const;
};

// The bounds of two groups of lights together.
LightBounds union_bounds(const LightBounds& a, const LightBounds& b);

// A cone of directions by its axis and half-angle: the BVH build unites cones in this form, so
// that it need not recover angles from cosines at every step.
struct DirectionCone {
    Vec3 w{0, 0, 1};
    float theta = 0;  // kPi or more: every direction
};
// The smallest cone holding both (pbrt-v4's DirectionCone union), widened by the error of the
// approximate angle between their axes.
DirectionCone union_cones(const DirectionCone& a, const DirectionCone& b);

// The orientation part of the build cost (the solid-angle measure of the emission cone), from
// the half-angles of the normals' cone and of the emission about each normal.
float orientation_measure(float theta_o, float theta_e);
float orientation_measure(const LightBounds& b);

// acos to within kAcosError radians (Abramowitz & Stegun 4.4.45), several times faster than the
// library's: the BVH build forms cones of many lights with it, widening them by the error.
inline float approximate_acos(float x) {
    float a = std::fabs(std::clamp(x, -1.0f, 1.0f));
    float r = std::sqrt(1 - a) * (1.5707288f + a * (-0.2121144f + a * (0.0742610f - 0.0187293f * a)));
    return x < 0 ? kPi - r : r;
}
constexpr float kAcosError = 4e-4f;

}  // namespace fiiray
