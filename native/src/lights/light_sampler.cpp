#include "fiiray/light_sampler.h"
#include <algorithm>

namespace fiiray {

LightSampler::LightSampler(const std::vector<std::shared_ptr<const Light>>& lights) {
    if (lights.empty()) return;
    std::vector<double> power(lights.size()), unbounded_power;
    std::vector<LightBounds> bounds;
    std::vector<int> bounded;
    unbounded_slot_.assign(lights.size(), -1);
    for (size_t i = 0; i < lights.size(); ++i) {
        power[i] = std::max(double(lights[i]->power()), 0.0);
        if (std::optional<LightBounds> b = lights[i]->bounds()) {
            bounds.push_back(*b);
            bounded.push_back(int(i));
        } else {
            unbounded_slot_[i] = int(unbounded_lights_.size());
            unbounded_lights_.push_back(int(i));
            unbounded_power.push_back(power[i]);
        }
    }
    power_ = Distribution1D(power);
    bvh_ = LightBvh(bounds, bounded);
    unbounded_ = Distribution1D(unbounded_power);
    if (unbounded_lights_.empty()) p_unbounded_ = 0;
    else if (bvh_.empty()) p_unbounded_ = 1;
    // n lights at infinity together n/(n+1) of the time (pbrt-v4's rule), not by power: the power
    // of a light at infinity grows with the scene's bounding disk and says little about what a
    // point receives, so choosing by power would starve the lamps of a scene under a sky.
    else p_unbounded_ = double(unbounded_lights_.size()) / double(unbounded_lights_.size() + 1);
}

SampledLight LightSampler::sample(const LightSampleContext* ctx, double u) const {
    SampledLight s;
    if (empty()) return s;
    if (!ctx) {
        s.light = int(power_.sample_discrete(u, &s.u_rest));
        s.pmf = float(power_.pmf(size_t(s.light)));
        return s;
    }
    if (u < p_unbounded_) {
        double rest = std::min(u / p_unbounded_, std::nextafter(1.0, 0.0));
        size_t k = unbounded_.sample_discrete(rest, &s.u_rest);
        s.light = unbounded_lights_[k];
        s.pmf = float(p_unbounded_ * unbounded_.pmf(k));
        return s;
    }
    double rest = std::min((u - p_unbounded_) / (1 - p_unbounded_), std::nextafter(1.0, 0.0));
    float pmf;
    s.light = bvh_.sample(ctx->p, ctx->n, rest, pmf, s.u_rest);
    s.pmf = s.light < 0 ? 0.0f : float((1 - p_unbounded_) * pmf);
    return s;
}

float LightSampler::pmf(const LightSampleContext* ctx, int light) const {
    if (!ctx) return float(power_.pmf(size_t(light)));
    int slot = unbounded_slot_[size_t(light)];
    if (slot >= 0) return float(p_unbounded_ * unbounded_.pmf(size_t(slot)));
    return float((1 - p_unbounded_) * bvh_.pmf(ctx->p, ctx->n, light));
}

size_t LightSampler::memory_bytes() const {
    return (power_.size() + unbounded_.size()) * sizeof(double) + bvh_.memory_bytes() +
           unbounded_slot_.size() * sizeof(int);
}

}  // namespace fiiray
