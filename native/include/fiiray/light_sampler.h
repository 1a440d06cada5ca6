// Chooses the light a sample draws from. The choice may depend on the shading point (a light
// BVH will); light paths, which start from no point, use the context-free choice.
#pragma once
#include <memory>
#include <vector>
#include "fiiray/distribution.h"
#include "fiiray/light.h"

namespace fiiray {

struct SampledLight {
    int light = -1;
    float pmf = 0;
    double u_rest = 0;  // what remains of the random number, uniform in [0, 1)
};

// Every light in proportion to its power.
class LightSampler {
public:
    LightSampler() = default;
    explicit LightSampler(const std::vector<std::shared_ptr<const Light>>& lights);

    bool empty() const { return distribution_.empty(); }
    SampledLight sample(const LightSampleContext& ctx, double u) const { return sample(u); }
    float pmf(const LightSampleContext& ctx, int light) const { return pmf(light); }
    SampledLight sample(double u) const;
    float pmf(int light) const { return float(distribution_.pmf(size_t(light))); }

private:
    Distribution1D distribution_;
};

// Two uniform floats combined into one uniform double with 48 bits of resolution.
inline double fine_uniform(Vec2 u) { return double(u.x) + double(u.y) * 0x1p-24; }

}  // namespace fiiray
