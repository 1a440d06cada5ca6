#include "fiiray/light_sampler.h"
#include <algorithm>

namespace fiiray {

LightSampler::LightSampler(const std::vector<std::shared_ptr<const Light>>& lights) {
    if (lights.empty()) return;
    std::vector<double> power(lights.size());
    for (size_t i = 0; i < lights.size(); ++i) power[i] = std::max(double(lights[i]->power()), 0.0);
    distribution_ = Distribution1D(power);
}

SampledLight LightSampler::sample(double u) const {
    SampledLight s;
    s.light = int(distribution_.sample_discrete(u, &s.u_rest));
    s.pmf = pmf(s.light);
    return s;
}

}  // namespace fiiray
