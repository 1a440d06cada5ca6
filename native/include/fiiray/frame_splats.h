// A whole-frame buffer that one thread splats into, through the pixel filter: a splat counts
// toward every pixel whose filter covers it, weighted as a camera sample there would be.
#pragma once
#include <cmath>
#include <cstdint>
#include <vector>
#include "fiiray/filter.h"
#include "fiiray/integrator.h"
#include "fiiray/radiance_clamp.h"

namespace fiiray {

class FrameSplats final : public SplatSink {
public:
    // `clamp`: the radiance clamp for each splat (0: none); Metropolis clamps before weighting.
    FrameSplats(int width, int height, const Filter& filter, float clamp = 0)
        : width_(width), height_(height), filter_(filter), clamp_(clamp), sums_(size_t(width) * height * 3, 0.0) {}
    void splat(Vec2 ndc, const Spectrum& value) override {
        if (!is_finite(value)) {
            ++nonfinite_;
            return;
        }
        const Spectrum v = clamp_radiance(value, clamp_);
        if (filter_.is_box() && filter_.radius() == 0.5f) {
            add(std::clamp(static_cast<int>(ndc.x * width_), 0, width_ - 1),
                std::clamp(static_cast<int>(ndc.y * height_), 0, height_ - 1), v);
            return;
        }
        // Continuous pixel coordinates, pixel centres at whole numbers.
        float px = ndc.x * width_ - 0.5f, py = ndc.y * height_ - 0.5f, r = filter_.radius();
        int x0 = std::max(0, static_cast<int>(std::ceil(px - r))), x1 = std::min(width_ - 1, static_cast<int>(std::floor(px + r)));
        int y0 = std::max(0, static_cast<int>(std::ceil(py - r))), y1 = std::min(height_ - 1, static_cast<int>(std::floor(py + r)));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                float w = filter_.eval({px - x, py - y});
                if (w != 0) add(x, y, v * w);
            }
    }
    const std::vector<double>& sums() const { return sums_; }
    uint64_t nonfinite() const { return nonfinite_; }

private:
    void add(int x, int y, const Spectrum& v) {
        double* p = &sums_[(size_t(y) * width_ + x) * 3];
        for (int c = 0; c < 3; ++c) p[c] += v[c];
    }
    int width_, height_;
    const Filter& filter_;
    float clamp_;
    std::vector<double> sums_;
    uint64_t nonfinite_ = 0;
};

// The sum of every thread's splats, added in thread order.
inline std::vector<double> sum_splats(const std::vector<std::unique_ptr<FrameSplats>>& splats, uint64_t& nonfinite) {
    std::vector<double> out(splats.empty() ? 0 : splats[0]->sums().size(), 0.0);
    for (const auto& s : splats) {
        for (size_t i = 0; i < out.size(); ++i) out[i] += s->sums()[i];
        nonfinite += s->nonfinite();
    }
    return out;
}

}  // namespace fiiray
