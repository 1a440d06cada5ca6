// Chooses the light a sample draws from. At a shading point the choice follows a light BVH's
// estimate of each light's contribution there; light paths, which start from no point, and the
// "power" setting choose in proportion to power alone. Lights without bounds (those at infinity)
// are chosen beside the BVH: n of them together n/(n+1) of the time, and one among them in
// proportion to power, so that a scene lit only from infinity is sampled by power exactly.
#pragma once
#include <memory>
#include <vector>
#include "fiiray/distribution.h"
#include "fiiray/light.h"
#include "fiiray/light_bvh.h"

namespace fiiray {

struct SampledLight {
    int light = -1;  // -1: no light can contribute here
    float pmf = 0;
    double u_rest = 0;  // what remains of the random number, uniform in [0, 1)
};

class LightSampler {
public:
    LightSampler() = default;
    explicit LightSampler(const std::vector<std::shared_ptr<const Light>>& lights);

    bool empty() const { return power_.empty(); }
    // By the light BVH at ctx, or by power when ctx is null.
    SampledLight sample(const LightSampleContext* ctx, double u) const;
    float pmf(const LightSampleContext* ctx, int light) const;
    SampledLight sample(double u) const { return sample(nullptr, u); }
    float pmf(int light) const { return pmf(nullptr, light); }
    size_t memory_bytes() const;

private:
    Distribution1D power_;      // over all lights
    LightBvh bvh_;              // over the lights with bounds
    Distribution1D unbounded_;  // over unbounded_lights_, by power
    std::vector<int> unbounded_lights_;
    std::vector<int> unbounded_slot_;  // by light: its place in unbounded_lights_, or -1
    double p_unbounded_ = 0;           // chance of choosing among the unbounded lights
};

// Two uniform floats combined into one uniform double with 48 bits of resolution.
inline double fine_uniform(Vec2 u) { return double(u.x) + double(u.y) * 0x1p-24; }

}  // namespace fiiray
