// Fresnel reflectance of a conductor (complex index of refraction eta + i k relative to the
// outside), unpolarised: the mean of the s and p reflectances of the complex Fresnel equations
// (Born & Wolf, Principles of Optics, 14.2; the form of pbrt-v4 section 9.3.6).
#pragma once
#include <complex>
#include "fiiray/vec.h"

namespace fiiray {

inline float fresnel_conductor(float cos_i, float eta, float k) {
    cos_i = std::clamp(cos_i, 0.0f, 1.0f);
    std::complex<float> n(eta, k);
    if (std::norm(n) == 0) return 1;  // eta = k = 0: the limit of a perfect reflector
    float sin2_i = 1 - cos_i * cos_i;
    std::complex<float> cos_t = std::sqrt(1.0f - sin2_i / (n * n));
    std::complex<float> r_par = (n * cos_i - cos_t) / (n * cos_i + cos_t);
    std::complex<float> r_perp = (cos_i - n * cos_t) / (cos_i + n * cos_t);
    float r = 0.5f * (std::norm(r_par) + std::norm(r_perp));
    return std::isfinite(r) ? std::min(r, 1.0f) : 1.0f;
}

inline Spectrum fresnel_conductor(float cos_i, const Spectrum& eta, const Spectrum& k) {
    return {fresnel_conductor(cos_i, eta.x, k.x), fresnel_conductor(cos_i, eta.y, k.y),
            fresnel_conductor(cos_i, eta.z, k.z)};
}

// Cosine-weighted hemispherical average 2 int F(mu) mu dmu = int F(sqrt(s)) ds of a Fresnel
// reflectance, by the midpoint rule in s (F is smooth in s; 16 points keep the error below 1e-3).
template <typename Fresnel>
Spectrum average_fresnel(const Fresnel& fresnel) {
    constexpr int n = 16;
    Spectrum sum;
    for (int i = 0; i < n; ++i) sum += fresnel(std::sqrt((i + 0.5f) / n));
    return sum * (1.0f / n);
}

inline Spectrum average_fresnel_conductor(const Spectrum& eta, const Spectrum& k) {
    return average_fresnel([&](float mu) { return fresnel_conductor(mu, eta, k); });
}

}  // namespace fiiray
