// Renders one chunk of a frame: a pixel rectangle times a range of sample indices, into sums
// that any number of chunks add up to the whole frame.
#pragma once
#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>
#include "fiiray/aov.h"
#include "fiiray/integrator.h"
#include "fiiray/scene.h"

namespace fiiray {

// Metropolis light transport in primary sample space ("pssmlt"), see metropolis.h.
struct MetropolisSettings {
    std::string integrator = "path";  // the integrator whose random numbers the chains mutate
    float large_step = 0.3f;          // probability that a mutation draws every number afresh
    int chains = 16;                  // independent chains per chunk
};

struct RenderSettings {
    int width = 512, height = 512;
    int max_depth = 8;
    std::string integrator = "path";
    std::string filter = "gaussian";
    std::string sampler = "sobol";
    std::string light_sampler = "bvh";  // "bvh": by estimated contribution at each point; "power"

    float filter_radius = 0;  // 0: the filter's usual radius
    StrategyFilter strategies;  // bidir only: which strategies to render, weighted or not
    MetropolisSettings metropolis;  // pssmlt only
    AovSet aovs;  // extra per-pixel buffers (aov.h); none by default
    float clamp = 0;  // radiance clamp (radiance_clamp.h); 0: off, the unbiased default
};

struct PixelRect {
    int x0, y0, x1, y1;  // half-open; y grows downward from the top row
    int width() const { return x1 - x0; }
    int height() const { return y1 - y0; }
};

struct ChunkBuffers {
    int width = 0, height = 0;
    // Per pixel: the sum of sign(filter) * L, the sum of the filter's mean weight (the sample
    // count for non-negative filters), and the sum of L^2. Pixel value = radiance / weight.
    std::vector<double> radiance;     // width*height*3
    std::vector<double> weight;       // width*height
    std::vector<double> radiance_sq;  // width*height*3
    // Integrators that splat (light tracing) also return the sum of their splats over the whole
    // frame (settings.width x settings.height x 3; empty otherwise). The frame's image is then
    // radiance / weight + splat / (samples per pixel): chunks' splats add like their other sums.
    std::vector<double> splat;
    AovBuffers aovs;  // the requested AOVs' filter-weighted sums, like radiance
    uint64_t nonfinite_samples = 0;   // samples discarded because they were NaN or infinite
    // Metropolis only: the brightness of the uniform points its chains saw, summed, and their
    // count. Their mean (over all chunks) scales the splats: see metropolis.h.
    double brightness_sum = 0;
    uint64_t brightness_samples = 0;
};

class RenderCancelled : public std::runtime_error {
public:
    RenderCancelled() : std::runtime_error("render cancelled") {}
};

// Called from the calling thread about every 100 ms with the fraction done; returning false cancels.
using ProgressFn = std::function<bool(double)>;

ChunkBuffers render_chunk(const Scene& scene, const RenderSettings& settings, PixelRect rect, uint64_t first_sample,
                          uint64_t sample_count, uint64_t seed, int threads, const std::atomic<bool>* cancel,
                          const ProgressFn& progress);

}  // namespace fiiray
