// The "F82-tint" Fresnel reflectance of an artist's metal (Kutz, Hasan & Edmondson 2021, "Novel
// aspects of the Adobe Standard Material"; Hoffman 2023, "Generalization of Adobe's Fresnel
// Model"), which Blender 4's Principled BSDF uses for its metallic component: Schlick's
// reflectance from F0 (the base colour) less a term peaking near grazing,
//   F(mu) = F0 + (1 - F0) (1 - mu)^5 - a mu (1 - mu)^6,
// with a chosen so that F at mu = 1/7 (about 82 degrees, where real metals dip) is the edge tint
// times Schlick's value there. Clamped to [0, 1]: dark F0 with a dark tint would go negative.
#pragma once
#include <algorithm>
#include "fiiray/vec.h"
#include "fresnel_conductor.h"

namespace fiiray {

class FresnelF82 {
public:
    FresnelF82(const Spectrum& f0, const Spectrum& edge_tint) : f0_(f0) {
        constexpr float mu = 1.0f / 7, x = 1 - mu, x5 = x * x * x * x * x;
        Spectrum schlick = f0 + (Spectrum(1.0f) - f0) * x5;
        a_ = schlick * (Spectrum(1.0f) - edge_tint) / (mu * x5 * x);
    }

    Spectrum operator()(float mu) const {
        mu = std::clamp(mu, 0.0f, 1.0f);
        float x = 1 - mu, x5 = x * x * x * x * x;
        Spectrum f = f0_ + (Spectrum(1.0f) - f0_) * x5 - a_ * (mu * x5 * x);
        return vmin(vmax(f, Spectrum(0.0f)), Spectrum(1.0f));
    }

    // Cosine-weighted hemispherical average, for the multiple-scattering colour.
    Spectrum average() const { return average_fresnel(*this); }

private:
    Spectrum f0_, a_;
};

}  // namespace fiiray
