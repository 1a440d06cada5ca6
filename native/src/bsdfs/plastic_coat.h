// What the plastics (a diffuse base under a dielectric coat: Mitsuba 3's plastic and
// roughplastic) share: their parameters, and how samples are split between the coat's
// reflection and the base, by the mean reflectances of the two (a texture counts with its largest
// values).
#pragma once
#include "fiiray/param_schema.h"
#include "fiiray/texture.h"

namespace fiiray {

struct PlasticSpecs {
    ParamSpec ior, diffuse, specular, nonlinear;
};
const PlasticSpecs& plastic_specs();  // bsdf_plastic.cpp

inline float specular_sampling_weight(const SpectrumInput& diffuse, const SpectrumInput& specular) {
    auto mean = [](const SpectrumInput& s) {
        Spectrum v = s.max_value();
        return (v.x + v.y + v.z) / 3;
    };
    float d = mean(diffuse), s = mean(specular);
    return d + s > 0 ? s / (d + s) : 0.5f;
}

// Probability of the coat's lobe when a fraction `coat` of the light reflects off the coat and
// the rest reaches the base.
inline float coat_probability(float coat, float weight) {
    float s = coat * weight, d = (1 - coat) * (1 - weight);
    return s + d > 0 ? s / (s + d) : 0.5f;
}

}  // namespace fiiray
