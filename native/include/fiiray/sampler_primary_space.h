// A point of primary sample space, the unit hypercube whose coordinates are the random numbers
// an integrator consumes, mutated by a Metropolis chain (Kelemen, Szirmay-Kalos, Antal and
// Csonka, "A Simple and Robust Mutation Strategy for the Metropolis Light Transport Algorithm",
// 2002). Integrators read it like any sampler; the chain proposes, then accepts or rejects.
//
// A new sampler is the chain's initial state: its coordinates are uniform numbers, realised
// lazily when first read (or preset). A coordinate read after k accepted iterations that did not
// read it receives its k pending perturbations then (up to a cap; the proposal stays symmetric,
// which is all detailed balance asks of it). Large steps replace every coordinate with a fresh
// uniform number.
#pragma once
#include <cstdint>
#include <vector>
#include "fiiray/sampler.h"

namespace fiiray {

class PrimarySampleSpaceSampler final : public Sampler {
public:
    static constexpr int kStreams = 3;

    // Every number, of the state and of its mutations, comes from a stream keyed by `seed`:
    // two samplers made alike and driven alike produce identical states.
    PrimarySampleSpaceSampler(uint64_t seed, float large_step_probability)
        : seed_(mix64(seed ^ 0xD1B54A32D192ED03ULL)), large_step_probability_(large_step_probability) {}

    // Gives coordinate `dim` of `stream` of the initial state a value (a stratified film
    // position, say) instead of a random one; only before the first iteration.
    void preset(int stream, uint32_t dim, float value);
    // Begins a proposal: a large step with the large-step probability, else a small
    // perturbation of every coordinate read.
    void start_iteration();
    void accept();
    void reject();  // back to the state before the proposal
    bool large_step() const { return large_; }
    // A number from the chain's own stream (for acceptance tests), not a coordinate.
    float uniform() { return u64_to_unit_float(mix64(seed_ + 0x9E3779B97F4A7C15ULL * ++counter_)); }

    void start_sample(uint32_t, uint32_t, uint64_t) override {}  // the chain, not the pixel, decides
    void start_stream(int stream) override { stream_ = stream < 0 ? 0 : stream % kStreams; }
    float next_1d() override;

private:
    struct Coordinate {
        float value = 0, backup = 0;
        uint64_t modified = 0, backup_modified = 0;  // the iteration that last changed it
        bool realised = false;
    };
    Coordinate& coordinate(uint32_t index);

    uint64_t seed_;
    uint64_t counter_ = 0;
    float large_step_probability_;
    std::vector<Coordinate> x_;
    std::vector<uint32_t> changed_;  // coordinates this proposal changed
    uint64_t iteration_ = 0, last_large_ = 0;
    bool large_ = false;
    int stream_ = 0;
    uint32_t next_[kStreams] = {0, 0, 0};
};

// For tests of the chain itself: runs `chains` independent chains of `steps` mutations on the
// density f(u) = g(u0) * (u0 < 1/2 ? h(u1) : 1), with g(x) = 1 + 0.8 cos(2 pi x) and
// h(x) = 1 + 0.8 sin(2 pi x), u1 read from stream 1 only when u0 < 1/2 (as a path that got
// longer reads more numbers). Returns every chain's final (u0, u1), u1 NaN where unread. The
// final states are independent draws from f once the chains have mixed: u0 follows g, and u1
// follows h where it is read.
std::vector<float> primary_space_test_chains(uint64_t seed, float large_step, int chains, int steps);

}  // namespace fiiray
