// An artist's radiance clamp (off by default): every value a sample adds to the film — a camera
// sample's estimate, or one splat of light tracing — is scaled down, hue kept, so that its
// largest channel is at most `max` (pbrt-v4's `maxcomponentvalue`). It trades fireflies for
// energy lost in bright caustics and highlights: the image is biased, and says so in its metadata.
#pragma once
#include "fiiray/vec.h"

namespace fiiray {

// `max` <= 0: no clamp. A non-finite `l` stays non-finite (NaN compares false; inf scales to
// NaN), so callers find it afterwards as they would unclamped.
inline Spectrum clamp_radiance(const Spectrum& l, float max) {
    if (!(max > 0)) return l;
    float m = max_component(l);
    return m > max ? l * (max / m) : l;
}

}  // namespace fiiray
