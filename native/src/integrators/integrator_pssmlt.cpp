// Primary-sample-space Metropolis light transport: the start pool, the chains, and the chunk they fill.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include "fiiray/filter.h"
#include "fiiray/frame_splats.h"
#include "fiiray/radiance_clamp.h"
#include "fiiray/metropolis.h"
#include "fiiray/parallel_render.h"
#include "fiiray/sampler_primary_space.h"
#include "fiiray/threads.h"

namespace fiiray {
namespace {

constexpr uint64_t kChainKey = 0x4F1BBCDCBFA53E0BULL;
// A chunk draws one stratified uniform point per this many mutations (and at least
// kMinPoolPerChain per chain): they estimate the brightness and are where chains start.
constexpr uint64_t kMutationsPerPoolPoint = 8;
constexpr uint64_t kMinPoolPerChain = 64;
// Bounds the pool's memory (12 bytes a point) on large frames at many samples per chunk.
constexpr uint64_t kMaxPoolPoints = uint64_t(1) << 22;
// Mutations per chunk, so that counts stay far from overflowing.
constexpr uint64_t kMaxMutations = uint64_t(1) << 56;
constexpr uint64_t kCancelCheckInterval = 256;  // mutations between checks of the stop flag

struct Contribution {
    Vec2 ndc;
    Spectrum value;
};

class RecordingSink final : public SplatSink {
public:
    RecordingSink(std::vector<Contribution>& out, float weight, float clamp) : out_(out), weight_(weight), clamp_(clamp) {}
    void splat(Vec2 ndc, const Spectrum& value) override {
        out_.push_back({ndc, clamp_radiance(value, clamp_) * weight_});
    }

private:
    std::vector<Contribution>& out_;
    float weight_, clamp_;
};

// Maps a point of primary sample space to its contributions and their brightness.
class PathSpace {
public:
    PathSpace(const Scene& scene, const RenderSettings& settings)
        : filter_(settings.filter, settings.filter_radius),
          margin_(std::max(0.0f, filter_.radius() - 0.5f)),
          camera_(make_camera(scene.camera(), settings.width, settings.height, margin_)),
          integrator_(make_integrator(settings.metropolis.integrator, settings.strategies)),
          ctx_{scene, *camera_, settings.width, settings.height, settings.max_depth, settings.light_sampler == "bvh"},
          lo_(-margin_ / settings.width, -margin_ / settings.height),
          extent_(1 + 2 * margin_ / settings.width, 1 + 2 * margin_ / settings.height),
          splat_weight_(float(double(settings.width) * settings.height / film_area())),
          clamp_(settings.clamp) {
        integrator_->check_scene(scene);
    }

    // The film positions reach as far beyond the film as its filter gathers from: the area they
    // cover, in pixels.
    double film_area() const {
        return (ctx_.width + 2.0 * margin_) * (ctx_.height + 2.0 * margin_);
    }
    const Filter& filter() const { return filter_; }

    // Brightness I of the sampler's current point; its contributions in `out`. A point with a
    // NaN or infinite contribution counts as black (and in `nonfinite`). The first two numbers
    // of stream 0 are the position on the (extended) film.
    float evaluate(Sampler& sampler, std::vector<Contribution>& out, uint64_t& nonfinite) const {
        out.clear();
        Vec2 u = sampler.next_2d();
        Vec2 ndc(lo_.x + extent_.x * u.x, lo_.y + extent_.y * u.y);
        Vec2 lens = sampler.next_2d();
        RecordingSink sink(out, splat_weight_, clamp_);
        Spectrum l = integrator_->li(ctx_, camera_->generate_ray(ndc, lens), sampler,
                                     integrator_->splats() ? &sink : nullptr);
        if (!is_black(l)) out.push_back({ndc, clamp_radiance(l, clamp_)});
        float brightness = 0;
        for (const Contribution& c : out) {
            if (!is_finite(c.value)) {
                ++nonfinite;
                out.clear();
                return 0;
            }
            brightness += std::max(0.0f, luminance(c.value));
        }
        return brightness;
    }

private:
    Filter filter_;
    float margin_;
    std::unique_ptr<Camera> camera_;
    std::unique_ptr<Integrator> integrator_;
    RenderContext ctx_;
    Vec2 lo_, extent_;
    // Camera rays cover the film and its margin, but an integrator's splats are normalised per
    // camera sample on the film alone (pixels / film area of them per point).
    float splat_weight_;
    float clamp_;  // applied to contributions before their brightness: the chain sees clamped light
};

void check_settings(const RenderSettings& s) {
    const MetropolisSettings& m = s.metropolis;
    if (m.integrator == "pssmlt")
        throw std::invalid_argument("pssmlt_integrator 'pssmlt' cannot drive itself; use path or bidir");
    if (!(m.large_step > 0 && m.large_step <= 1))
        throw std::invalid_argument("pssmlt_large_step must lie in (0, 1], got " + std::to_string(m.large_step));
    if (m.chains < 1) throw std::invalid_argument("pssmlt_chains must be at least 1");
}

// The chunk's uniform points: a jittered grid over the film, one point per cell. Point i's other
// coordinates come from its own seed, so a chain that starts there replays it exactly.
class StartPool {
public:
    StartPool(uint64_t key, uint64_t points, double aspect) : key_(key) {
        nx_ = std::max<uint64_t>(1, uint64_t(std::llround(std::sqrt(double(points) * aspect))));
        ny_ = std::max<uint64_t>(1, (points + nx_ - 1) / nx_);
    }
    uint64_t size() const { return nx_ * ny_; }
    PrimarySampleSpaceSampler point(uint64_t i, float large_step) const {
        uint64_t seed = mix64(key_ + 0x9E3779B97F4A7C15ULL * (i + 1));
        PrimarySampleSpaceSampler x(seed, large_step);
        uint64_t jitter = mix64(seed ^ 0xBF58476D1CE4E5B9ULL);
        x.preset(0, 0, std::min(0x1.fffffep-1f, float((i % nx_ + u64_to_unit_float(jitter)) / double(nx_))));
        x.preset(0, 1, std::min(0x1.fffffep-1f, float((i / nx_ + u64_to_unit_float(mix64(jitter))) / double(ny_))));
        return x;
    }

private:
    uint64_t key_, nx_ = 1, ny_ = 1;
};

// One chain of `mutations` proposals from `x` (its brightness `i_current`), depositing into
// `film`, scaled by `scale`. Returns false if stopped before the end.
bool run_chain(const PathSpace& space, PrimarySampleSpaceSampler x, float i_current, uint64_t mutations,
               double scale, FrameSplats& film, const ParallelRun& run, std::atomic<uint64_t>& done,
               uint64_t& nonfinite) {
    std::vector<Contribution> current, proposed;
    space.evaluate(x, current, nonfinite);  // the start's contributions (its brightness is known)
    auto deposit = [&](const std::vector<Contribution>& items, double weight) {
        for (const Contribution& c : items) film.splat(c.ndc, c.value * static_cast<float>(weight));
    };
    for (uint64_t i = 0; i < mutations; ++i) {
        if ((i % kCancelCheckInterval) == kCancelCheckInterval - 1) {
            done.fetch_add(kCancelCheckInterval, std::memory_order_relaxed);
            if (run.stopped()) return false;
        }
        x.start_iteration();
        float i_proposed = space.evaluate(x, proposed, nonfinite);
        double accept = std::min(1.0, double(i_proposed) / i_current);
        if (accept > 0) deposit(proposed, scale * accept / i_proposed);
        if (accept < 1) deposit(current, scale * (1 - accept) / i_current);
        if (x.uniform() < accept) {
            x.accept();
            std::swap(current, proposed);
            i_current = i_proposed;
        } else {
            x.reject();
        }
    }
    done.fetch_add(mutations % kCancelCheckInterval, std::memory_order_relaxed);
    return true;
}

}  // namespace

ChunkBuffers render_metropolis_chunk(const Scene& scene, const RenderSettings& settings, PixelRect rect,
                                     uint64_t first_sample, uint64_t sample_count, uint64_t seed, int threads,
                                     const std::atomic<bool>* cancel, const ProgressFn& progress) {
    check_settings(settings);
    if (rect.x0 != 0 || rect.y0 != 0 || rect.x1 != settings.width || rect.y1 != settings.height)
        throw std::invalid_argument(
            "pssmlt renders whole frames (its chains wander over every pixel): the chunk's rectangle must be (0, 0, " +
            std::to_string(settings.width) + ", " + std::to_string(settings.height) + "); use progressive mode");
    const MetropolisSettings& m = settings.metropolis;
    const PathSpace space(scene, settings);
    const uint64_t pixels = uint64_t(settings.width) * settings.height;
    if (sample_count > kMaxMutations / pixels)
        throw std::invalid_argument("pssmlt: " + std::to_string(sample_count) + " samples per pixel of a " +
                                    std::to_string(pixels) + "-pixel frame are too many for one chunk; split them");
    const uint64_t mutations = sample_count * pixels;
    const uint64_t chains = uint64_t(m.chains);
    const uint64_t chunk_key = mix64(mix64(seed ^ kChainKey) ^ mix64(first_sample + 0x632BE59BD9B4E019ULL));
    const uint64_t pool_points =
        std::min(kMaxPoolPoints, std::max(mutations / kMutationsPerPoolPoint, chains * kMinPoolPerChain));
    const StartPool pool(chunk_key, pool_points, double(settings.width) / settings.height);
    const uint64_t total_work = pool.size() + mutations;
    threads = std::min<int>(resolve_threads(threads), int(chains));
    std::atomic<uint64_t> done{0};
    std::vector<uint64_t> nonfinite(threads, 0);

    // The pool's brightness, in parallel.
    std::vector<float> brightness(pool.size(), 0.0f);
    std::atomic<uint64_t> next_point{0};
    ParallelRun pool_run;
    pool_run.cancel = cancel;
    constexpr uint64_t kBatch = 64;
    run_parallel(
        pool_run, threads,
        [&](int t) {
            std::vector<Contribution> items;
            for (uint64_t b; (b = next_point.fetch_add(kBatch)) < pool.size() && !pool_run.stopped();) {
                for (uint64_t i = b; i < std::min(pool.size(), b + kBatch); ++i) {
                    PrimarySampleSpaceSampler x = pool.point(i, m.large_step);
                    brightness[i] = space.evaluate(x, items, nonfinite[t]);
                }
                done.fetch_add(kBatch, std::memory_order_relaxed);
            }
        },
        [&] { return double(done.load()) / double(total_work); }, progress);
    if (pool_run.stopped()) throw RenderCancelled();
    std::vector<double> cdf(pool.size());
    double total = 0;  // summed in index order: the same on any number of threads
    for (uint64_t i = 0; i < pool.size(); ++i) cdf[i] = total += brightness[i];

    // Chains start at pool points drawn in proportion to brightness (systematic resampling).
    std::vector<std::unique_ptr<FrameSplats>> films;
    for (int t = 0; t < threads; ++t)
        films.push_back(std::make_unique<FrameSplats>(settings.width, settings.height, space.filter()));
    const double scale = space.film_area() / double(pixels);
    std::atomic<uint64_t> next_chain{0}, chains_done{0};
    ParallelRun run;
    run.cancel = cancel;
    if (total > 0) {
        run_parallel(
            run, threads,
            [&](int t) {
                for (uint64_t c; (c = next_chain.fetch_add(1)) < chains && !run.stopped();) {
                    double u = u64_to_unit_float(mix64(chunk_key ^ 0x94D049BB133111EBULL));
                    double pick = total * (double(c) + u) / double(chains);
                    uint64_t start = std::min<uint64_t>(std::upper_bound(cdf.begin(), cdf.end(), pick) - cdf.begin(),
                                                        pool.size() - 1);
                    uint64_t length = mutations / chains + (c < mutations % chains ? 1 : 0);
                    if (run_chain(space, pool.point(start, m.large_step), brightness[start], length, scale, *films[t], run,
                                  done, nonfinite[t]))
                        chains_done.fetch_add(1);
                }
            },
            [&] { return double(done.load()) / double(total_work); }, progress);
        if (chains_done.load() < chains) throw RenderCancelled();
    }
    if (progress) progress(1.0);

    ChunkBuffers out;
    out.width = settings.width;
    out.height = settings.height;
    out.radiance.assign(pixels * 3, 0.0);
    out.weight.assign(pixels, double(sample_count));
    out.radiance_sq.assign(pixels * 3, 0.0);
    out.brightness_sum = total;
    out.brightness_samples = pool.size();
    for (uint64_t n : nonfinite) out.nonfinite_samples += n;
    out.splat = sum_splats(films, out.nonfinite_samples);
    return out;
}

}  // namespace fiiray
