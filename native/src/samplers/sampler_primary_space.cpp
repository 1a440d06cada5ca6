#include "fiiray/sampler_primary_space.h"
#include <algorithm>
#include <cmath>

namespace fiiray {
namespace {

// Kelemen et al.'s perturbation: an exponentially distributed offset between 1/1024 and 1/64 in
// a random direction, wrapping around the unit interval.
constexpr float kSmallest = 1.0f / 1024, kLargest = 1.0f / 64;
// Pending perturbations applied at most to a coordinate read after many iterations: beyond a
// few dozen the composition is close to uniform on this scale anyway.
constexpr uint64_t kMaxPendingPerturbations = 32;

float perturb(float v, float u) {
    bool up = u < 0.5f;
    float t = up ? 2 * u : 2 * u - 1;
    float offset = kLargest * std::exp(-std::log(kLargest / kSmallest) * t);
    v = up ? v + offset : v - offset;
    v -= std::floor(v);
    return v < 1.0f ? v : 0.0f;  // rounding of v - floor(v) can give exactly 1
}

}  // namespace

void PrimarySampleSpaceSampler::start_iteration() {
    ++iteration_;
    large_ = uniform() < large_step_probability_;
    stream_ = 0;
    std::fill(std::begin(next_), std::end(next_), 0u);
    changed_.clear();
}

void PrimarySampleSpaceSampler::accept() {
    if (large_) last_large_ = iteration_;
    changed_.clear();
}

void PrimarySampleSpaceSampler::reject() {
    for (uint32_t i : changed_) {
        Coordinate& c = x_[i];
        c.value = c.backup;
        c.modified = c.backup_modified;
    }
    changed_.clear();
    // A rejected proposal leaves the state as it was: it is not an iteration that perturbed the
    // coordinates it did not read.
    --iteration_;
}

PrimarySampleSpaceSampler::Coordinate& PrimarySampleSpaceSampler::coordinate(uint32_t index) {
    if (index >= x_.size()) x_.resize(std::max<size_t>(index + 1, x_.size() * 2));
    return x_[index];
}

void PrimarySampleSpaceSampler::preset(int stream, uint32_t dim, float value) {
    Coordinate& c = coordinate(dim * kStreams + uint32_t(stream));
    c.value = value;
    c.modified = 0;
    c.realised = true;
}

float PrimarySampleSpaceSampler::next_1d() {
    uint32_t index = next_[stream_]++ * kStreams + stream_;
    Coordinate& c = coordinate(index);
    // A coordinate never read before, or not read since an accepted large step, holds a uniform
    // number it has not been asked for yet: realise it now.
    if (!c.realised || c.modified < last_large_) {
        c.value = uniform();
        c.modified = last_large_;
        c.realised = true;
    }
    if (iteration_ > 0 && c.modified != iteration_) {  // a proposal is being made: mutate
        c.backup = c.value;
        c.backup_modified = c.modified;
        if (large_) {
            c.value = uniform();
        } else {
            uint64_t pending = std::min(iteration_ - c.modified, kMaxPendingPerturbations);
            for (uint64_t k = 0; k < pending; ++k) c.value = perturb(c.value, uniform());
        }
        c.modified = iteration_;
        changed_.push_back(index);
    }
    return c.value;
}

std::vector<float> primary_space_test_chains(uint64_t seed, float large_step, int chains, int steps) {
    struct State {
        float u0, u1, f;
    };
    auto evaluate = [](PrimarySampleSpaceSampler& x) {
        constexpr float kTwoPi = 6.2831853f;
        State s{x.next_1d(), std::nanf(""), 0};
        s.f = 1 + 0.8f * std::cos(kTwoPi * s.u0);
        if (s.u0 < 0.5f) {
            x.start_stream(1);
            s.u1 = x.next_1d();
            s.f *= 1 + 0.8f * std::sin(kTwoPi * s.u1);
        }
        return s;
    };
    std::vector<float> out;
    for (int c = 0; c < chains; ++c) {
        PrimarySampleSpaceSampler x(mix64(seed + 0x9E3779B97F4A7C15ULL * uint64_t(c + 1)), large_step);
        State current = evaluate(x);
        for (int i = 0; i < steps; ++i) {
            x.start_iteration();
            State proposed = evaluate(x);
            if (x.uniform() < std::min(1.0f, proposed.f / current.f)) {
                x.accept();
                current = proposed;
            } else {
                x.reject();
            }
        }
        out.push_back(current.u0);
        out.push_back(current.u1);
    }
    return out;
}

}  // namespace fiiray
