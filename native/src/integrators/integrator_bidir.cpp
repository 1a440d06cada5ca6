// Bidirectional path tracing (Veach's thesis, chapter 10). Each sample traces a camera subpath
// and a light subpath and joins them in every way: s light vertices and t camera vertices, for
// s = 0 (the camera path hits an emitter), s = 1 (a freshly sampled light point: next-event
// estimation), t = 1 (the light path connects to the camera and splats) and every inner
// connection. Each strategy is weighted by the power heuristic over all strategies that could
// have made the same path; the weight walks the ratios of the vertices' forward and reverse
// area densities along the path, so a strategy costs O(path length).
//
// Vertices reached through a delta lobe (mirror, glass) cannot be connected to: strategies that
// would are left out of the weights, and the delta densities are stored as 1 so that they cancel
// between the strategies that remain. Light subpaths carry importance and use Veach's adjoint
// correction for shading normals, as the light tracer does. Camera paths that escape see the
// environment (no other strategy samples it).
#include <vector>
#include "fiiray/integrator.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

// Subpaths stop here even when max_depth is unbounded (Russian roulette ends them long before).
constexpr int kMaxBidirVertices = 258;

enum class Kind { Camera, Light, Surface };

struct Vertex {
    Kind kind = Kind::Surface;
    Vec3 p, n, p_error;     // n: geometric normal; the camera's is unused
    SurfaceInteraction si;  // surfaces only
    Spectrum beta;          // light vertices: Le / pdf_area
    float pdf_fwd = 0;      // area density of this vertex from its own subpath's direction
    float pdf_rev = 0;      // ... and from the other direction
    bool delta = false;     // the bounce sampled here was a delta lobe
    int light = -1;         // the area light a light vertex or an emissive surface is on

    // Whether a connection can end here: not on a surface whose every lobe is a delta.
    bool connectible() const { return kind != Kind::Surface || !si.material->bsdf->is_delta(); }
};

float adjoint_correction(const SurfaceInteraction& si, const Vec3& wo, const Vec3& wi) {
    const Vec3& ns = si.shading.n;
    float denom = std::fabs(dot(wo, si.ng)) * std::fabs(dot(wi, ns));
    return denom > 0 ? std::fabs(dot(wo, ns)) * std::fabs(dot(wi, si.ng)) / denom : 0.0f;
}

// A solid-angle density at `from` toward `to`, as an area density at `to`.
float to_area(float pdf_dir, const Vertex& from, const Vertex& to) {
    Vec3 d = to.p - from.p;
    float dist2 = length_squared(d);
    if (!(dist2 > 0)) return 0;
    if (to.kind == Kind::Camera) return pdf_dir / dist2;
    return pdf_dir * std::fabs(dot(to.n, d)) / (dist2 * std::sqrt(dist2));
}

// Density of an area light at (p, front normal n) emitting toward `to`.
float emission_pdf(const AreaLight& light, const Vec3& p, const Vec3& n, const Vertex& to) {
    Vec3 d = to.p - p;
    float dist = length(d);
    if (!(dist > 0)) return 0;
    float c = dot(n, d) / dist;
    float pdf_dir = light.two_sided ? 0.5f * std::fabs(c) * kInvPi : std::max(c, 0.0f) * kInvPi;
    Vertex from;
    from.p = p;
    return to_area(pdf_dir, from, to);
}

// Area density at `next` of vertex `v` sampling it, having been reached from `prev` (nullptr for
// the first vertex of a subpath: the camera, or a point on a light).
float pdf_next(const RenderContext& ctx, const Vertex& v, const Vertex* prev, const Vertex& next) {
    if (v.kind == Kind::Camera) return ctx.camera.pdf_point(v.p, next.p, next.n);
    if (prev == nullptr) return emission_pdf(ctx.scene.lights().light(v.light), v.p, v.n, next);
    const SurfaceInteraction& si = v.si;
    Vec3 wo_world = normalize(prev->p - v.p), wi_world = normalize(next.p - v.p);
    Vec3 wo = si.shading.to_local(wo_world), wi = si.shading.to_local(wi_world);
    if (!consistent_side(si, wo_world, wo) || !consistent_side(si, wi_world, wi)) return 0;
    // The density does not depend on the transport mode.
    float pdf = si.material->bsdf->pdf(BSDFContext{TransportMode::Radiance, si.uv}, wo, wi);
    return to_area(pdf, v, next);
}

// Appends the vertices a random walk from `ray` reaches, at most `max_vertices` of them.
// `pdf_dir` is the solid-angle density of the ray's direction at the path's last vertex.
void random_walk(const RenderContext& ctx, Ray ray, Spectrum beta, float pdf_dir, TransportMode mode,
                 Sampler& sampler, std::vector<Vertex>& path, int max_vertices, Spectrum* escaped) {
    const Scene& scene = ctx.scene;
    float pdf_fwd = pdf_dir;
    bool after_delta = false;  // pdf_fwd is a delta lobe's, stored as 1 unconverted
    float eta_scale = 1;
    for (int added = 0; added < max_vertices; ++added) {
        Hit hit;
        if (!scene.intersect(ray, hit)) {
            if (escaped) *escaped += beta * scene.environment();
            return;
        }
        Vertex v;
        v.si = scene.interaction(ray, hit);
        v.p = v.si.p;
        v.n = v.si.ng;
        v.p_error = v.si.p_error;
        v.beta = beta;
        v.light = v.si.light;
        v.pdf_fwd = after_delta ? 1.0f : to_area(pdf_fwd, path.back(), v);
        path.push_back(v);
        if (added + 1 >= max_vertices) return;

        Vertex& cur = path.back();
        Vertex& before = path[path.size() - 2];
        const SurfaceInteraction& si = cur.si;
        const BSDF& bsdf = *si.material->bsdf;
        BSDFContext bctx{mode, si.uv};
        Vec3 wo_world = -ray.d / length(ray.d);
        Vec3 wo = si.shading.to_local(wo_world);
        if (!consistent_side(si, wo_world, wo)) return;
        std::optional<Bounce> bounce = sample_bounce(si, bsdf, bctx, wo, sampler);
        if (!bounce) return;
        const BSDFSample& bs = bounce->sample;
        beta *= bs.weight;
        if (mode == TransportMode::Importance) beta *= adjoint_correction(si, wo_world, bounce->wi_world);
        else eta_scale *= bs.eta * bs.eta;
        pdf_fwd = bs.pdf;
        after_delta = bs.delta;
        if (bs.delta) {
            cur.delta = true;
            before.pdf_rev = 1;  // cancels: see the header comment
        } else {
            before.pdf_rev = to_area(bsdf.pdf(bctx, bs.wi, wo), cur, before);
        }
        ray = spawn_ray(si.p, si.p_error, si.ng, bounce->wi_world);
        int segments = int(path.size()) - 1;
        if (segments >= kRouletteDepth && !survives_roulette(beta, eta_scale, sampler)) return;
        if (is_black(beta)) return;
    }
}

// The subpaths of one sample and how strategy (s, t) joins them.
struct Subpaths {
    std::vector<Vertex> light, camera;
};

// The random numbers a connection draws for itself: a lens point (t = 1), a light point (s = 1).
struct ConnectionSamples {
    Vec2 lens, light_pick, light_point;
};

// The power-heuristic weight of strategy (s, t). A strategy may sample an end vertex itself
// instead of taking its subpath's: the light point of next-event estimation (`own_light`, s = 1)
// or the lens point of a camera connection (`own_camera`, t = 1).
float mis_weight(const RenderContext& ctx, const Subpaths& paths, const Vertex* own_light, const Vertex* own_camera,
                 int s, int t) {
    struct Pdfs {
        float fwd, rev;
        bool delta;
    };
    // Copies of the densities, changed for this strategy where it differs from how the
    // subpaths were traced.
    Pdfs light[kMaxBidirVertices], camera[kMaxBidirVertices];
    for (int i = 0; i < s; ++i)
        light[i] = {paths.light[i].pdf_fwd, paths.light[i].pdf_rev, paths.light[i].delta};
    for (int i = 0; i < t; ++i)
        camera[i] = {paths.camera[i].pdf_fwd, paths.camera[i].pdf_rev, paths.camera[i].delta};
    const Vertex* qs = s > 0 ? (own_light ? own_light : &paths.light[s - 1]) : nullptr;
    const Vertex* pt = own_camera ? own_camera : &paths.camera[t - 1];
    const Vertex* qs_minus = s > 1 ? &paths.light[s - 2] : nullptr;
    const Vertex* pt_minus = t > 1 ? &paths.camera[t - 2] : nullptr;
    if (own_light) light[0] = {own_light->pdf_fwd, 0, false};
    if (own_camera) camera[0] = {1, 0, false};
    if (s > 0) light[s - 1].delta = false;
    camera[t - 1].delta = false;

    const LightSampler& lights = ctx.scene.lights();
    camera[t - 1].rev = s > 0 ? pdf_next(ctx, *qs, qs_minus, *pt) : lights.light(pt->light).pdf_area;
    if (pt_minus)
        camera[t - 2].rev = s > 0 ? pdf_next(ctx, *pt, qs, *pt_minus) : pdf_next(ctx, *pt, nullptr, *pt_minus);
    if (qs) light[s - 1].rev = pdf_next(ctx, *pt, pt_minus, *qs);
    if (qs_minus) light[s - 2].rev = pdf_next(ctx, *qs, pt, *qs_minus);

    auto ratio = [](float num, float den) { return den > 0 ? (num / den) * (num / den) : 0.0f; };
    float sum = 0, r = 1;
    // Strategies with fewer camera vertices: camera[i] generated from the light side instead.
    for (int i = t - 1; i > 0; --i) {
        r *= ratio(camera[i].rev, camera[i].fwd);
        if (!camera[i].delta && !camera[i - 1].delta) sum += r;
    }
    r = 1;
    for (int i = s - 1; i >= 0; --i) {
        r *= ratio(light[i].rev, light[i].fwd);
        if (!light[i].delta && !(i > 0 && light[i - 1].delta)) sum += r;
    }
    return 1 / (1 + sum);
}

bool unoccluded(const Scene& scene, const Vertex& a, const Vertex& b) {
    return !scene.occluded(spawn_ray_to(a.p, a.p_error, a.n, b.p, b.p_error, b.n));
}

// f * |cos| at a surface vertex toward `to`, having been reached from `from`.
Spectrum surface_f(const Vertex& v, const Vec3& from, const Vec3& to, TransportMode mode) {
    const SurfaceInteraction& si = v.si;
    Vec3 wo_world = normalize(from - v.p), wi_world = normalize(to - v.p);
    Vec3 wo = si.shading.to_local(wo_world), wi = si.shading.to_local(wi_world);
    if (!consistent_side(si, wo_world, wo) || !consistent_side(si, wi_world, wi)) return {};
    Spectrum f = si.material->bsdf->eval(BSDFContext{mode, si.uv}, wo, wi);
    if (mode == TransportMode::Importance) f *= adjoint_correction(si, wo_world, wi_world);
    return f;
}

class BidirIntegrator final : public Integrator {
public:
    explicit BidirIntegrator(StrategyFilter filter) : filter_(filter) {}
    bool splats() const override { return true; }

    Spectrum li(const RenderContext& ctx, const Ray& primary, Sampler& sampler, SplatSink* splats) const override {
        const Scene& scene = ctx.scene;
        if (ctx.max_depth == 0) return {};
        const int max_segments = ctx.max_depth < 0 ? kMaxBidirVertices - 2 : std::min(ctx.max_depth, kMaxBidirVertices - 2);
        Subpaths paths;
        paths.camera.reserve(max_segments + 1);
        paths.light.reserve(max_segments);

        Vertex cam;
        cam.kind = Kind::Camera;
        cam.p = primary.o;
        cam.beta = Spectrum(1.0f);
        cam.pdf_fwd = 1;
        paths.camera.push_back(cam);
        Spectrum escaped;
        random_walk(ctx, primary, Spectrum(1.0f), 1.0f, TransportMode::Radiance, sampler, paths.camera, max_segments,
                    &escaped);
        // The camera ray's own density cancels between strategies except where a light path
        // reaches the first camera vertex: use the camera's density there.
        if (paths.camera.size() > 1) paths.camera[1].pdf_fwd = ctx.camera.pdf_point(cam.p, paths.camera[1].p, paths.camera[1].n);

        const LightSampler& lights = scene.lights();
        sampler.start_stream(1);
        if (!lights.empty() && max_segments >= 1) {
            double u_pick = fine_uniform(sampler.next_2d());
            Vec2 u_point = sampler.next_2d(), u_dir = sampler.next_2d();
            EmissionSample e = lights.sample_emission(u_pick, u_point, u_dir, sampler.next_1d());
            float cos_dir = dot(e.n, e.ray.d);
            if (e.pdf_dir > 0 && cos_dir > 0 && e.pdf_area > 0) {
                Vertex lv;
                lv.kind = Kind::Light;
                lv.p = e.p;
                lv.n = e.n;
                lv.p_error = e.p_error;
                lv.beta = e.radiance * (1 / e.pdf_area);
                lv.pdf_fwd = e.pdf_area;
                lv.light = e.light;
                paths.light.push_back(lv);
                Spectrum beta = e.radiance * (cos_dir / (e.pdf_area * e.pdf_dir));
                random_walk(ctx, e.ray, beta, e.pdf_dir, TransportMode::Importance, sampler, paths.light,
                            max_segments - 1, nullptr);
            }
        }

        sampler.start_stream(2);
        Spectrum radiance = escaped;
        const int n_camera = int(paths.camera.size()), n_light = int(paths.light.size());
        const int s_max = std::max(n_light, lights.empty() ? 0 : 1);
        for (int t = 1; t <= n_camera; ++t) {
            for (int s = 0; s <= s_max; ++s) {
                int segments = s + t - 1;
                if (segments < 1 || segments > max_segments) continue;
                if (t == 1 && s == 0) continue;
                // Next-event estimation samples its own light point; a camera connection needs
                // the light subpath's vertex.
                if (s > n_light && !(s == 1 && t >= 2)) continue;
                // Drawn whether or not the strategy is rendered, so that a strategy filter
                // leaves every other strategy's random numbers as they were.
                ConnectionSamples u;
                if (t == 1) u.lens = sampler.next_2d();
                if (s == 1 && t >= 2) {
                    u.light_pick = sampler.next_2d();
                    u.light_point = sampler.next_2d();
                }
                if (!filter_.keeps(s, t)) continue;
                Vec2 ndc;
                Spectrum l = connect(ctx, paths, s, t, u, ndc);
                if (is_black(l)) continue;
                if (t == 1) {
                    if (splats) splats->splat(ndc, l);
                } else {
                    radiance += l;
                }
            }
        }
        return radiance;
    }

private:
    Spectrum connect(const RenderContext& ctx, const Subpaths& paths, int s, int t, const ConnectionSamples& u,
                     Vec2& ndc) const {
        const Scene& scene = ctx.scene;
        const LightSampler& lights = scene.lights();
        Vertex sampled;
        Spectrum l;
        if (s == 0) {
            const Vertex& pt = paths.camera[t - 1];
            if (pt.kind != Kind::Surface || pt.light < 0) return {};
            Vec3 w = normalize(paths.camera[t - 2].p - pt.p);
            l = pt.beta * LightSampler::emitted(lights.light(pt.light), pt.n, w);
        } else if (t == 1) {
            const Vertex& qs = paths.light[s - 1];
            if (!qs.connectible()) return {};
            std::optional<CameraConnection> c = ctx.camera.connect(qs.p, u.lens);
            if (!c) return {};
            sampled.kind = Kind::Camera;
            sampled.p = c->p_lens;
            if (qs.kind == Kind::Light) {
                // A light vertex's beta already holds Le; it emits toward the lens or not.
                if (is_black(LightSampler::emitted(lights.light(qs.light), qs.n, c->wi))) return {};
                l = qs.beta * std::fabs(dot(qs.n, c->wi));
            } else {
                l = qs.beta * surface_f(qs, paths.light[s - 2].p, c->p_lens, TransportMode::Importance);
            }
            if (is_black(l)) return {};
            l *= c->importance;
            if (is_black(l) || !unoccluded(scene, qs, sampled)) return {};
            ndc = c->ndc;
        } else if (s == 1) {
            const Vertex& pt = paths.camera[t - 1];
            if (!pt.connectible()) return {};
            LightSample ls = lights.sample(fine_uniform(u.light_pick), u.light_point);
            sampled.kind = Kind::Light;
            sampled.p = ls.p;
            sampled.n = ls.n;
            sampled.p_error = ls.p_error;
            sampled.pdf_fwd = ls.pdf_area;
            sampled.light = ls.light;
            Vec3 d = ls.p - pt.p;
            float dist2 = length_squared(d);
            if (!(dist2 > 0) || !(ls.pdf_area > 0)) return {};
            Vec3 w = d / std::sqrt(dist2);
            Spectrum le = LightSampler::emitted(lights.light(ls.light), ls.n, -w);
            if (is_black(le)) return {};
            Spectrum f = surface_f(pt, paths.camera[t - 2].p, ls.p, TransportMode::Radiance);
            l = pt.beta * f * le * (std::fabs(dot(ls.n, w)) / (dist2 * ls.pdf_area));
            if (is_black(l) || !unoccluded(scene, pt, sampled)) return {};
        } else {
            const Vertex& qs = paths.light[s - 1];
            const Vertex& pt = paths.camera[t - 1];
            if (!qs.connectible() || !pt.connectible()) return {};
            Vec3 d = pt.p - qs.p;
            float dist2 = length_squared(d);
            if (!(dist2 > 0)) return {};
            Spectrum fq = surface_f(qs, paths.light[s - 2].p, pt.p, TransportMode::Importance);
            if (is_black(fq)) return {};
            Spectrum fp = surface_f(pt, paths.camera[t - 2].p, qs.p, TransportMode::Radiance);
            l = qs.beta * fq * fp * pt.beta / dist2;
            if (is_black(l) || !unoccluded(scene, qs, pt)) return {};
        }
        if (is_black(l) || !filter_.weighted) return l;
        const Vertex* own_light = (s == 1 && t >= 2) ? &sampled : nullptr;
        const Vertex* own_camera = t == 1 ? &sampled : nullptr;
        return l * mis_weight(ctx, paths, own_light, own_camera, s, t);
    }

    StrategyFilter filter_;
};

// Area densities of every vertex of a full path x[0] (on a light) ... x[n-1] (the camera) as
// the light side and the camera side would generate it: what each split s of the path into
// subpaths uses as forward and reverse densities. Delta bounces count as 1, as in random_walk.
void full_path_pdfs(const RenderContext& ctx, std::vector<Vertex>& x, std::vector<float>& from_light,
                    std::vector<float>& from_camera) {
    int n = int(x.size());
    from_light.assign(n, 0);
    from_camera.assign(n, 0);
    auto delta = [&](int i) { return x[i].kind == Kind::Surface && !x[i].connectible(); };
    from_light[0] = ctx.scene.lights().light(x[0].light).pdf_area;
    for (int i = 1; i < n; ++i)
        from_light[i] = delta(i - 1) ? 1.0f : pdf_next(ctx, x[i - 1], i >= 2 ? &x[i - 2] : nullptr, x[i]);
    from_camera[n - 1] = 1;
    for (int i = n - 2; i >= 0; --i)
        from_camera[i] = delta(i + 1) ? 1.0f : pdf_next(ctx, x[i + 1], i + 2 < n ? &x[i + 2] : nullptr, x[i]);
    for (int i = 0; i < n; ++i) x[i].delta = delta(i);
}

}  // namespace

std::vector<float> bidir_mis_weight_sums(const Scene& scene, const Camera& camera, int width, int height,
                                         int max_depth, int samples, uint64_t seed) {
    RenderContext ctx{scene, camera, width, height, max_depth};
    const LightSampler& lights = scene.lights();
    std::vector<float> sums;
    if (lights.empty()) return sums;
    IndependentSampler sampler(seed);
    for (int i = 0; i < samples; ++i) {
        sampler.start_sample(uint32_t(i % width), uint32_t(i / width % height), uint64_t(i));
        Vec2 ndc = sampler.next_2d();
        Subpaths paths;
        Vertex cam;
        cam.kind = Kind::Camera;
        Ray primary = camera.generate_ray(ndc, sampler.next_2d());
        cam.p = primary.o;
        paths.camera.push_back(cam);
        random_walk(ctx, primary, Spectrum(1.0f), 1.0f, TransportMode::Radiance, sampler, paths.camera, max_depth,
                    nullptr);
        EmissionSample e =
            lights.sample_emission(fine_uniform(sampler.next_2d()), sampler.next_2d(), sampler.next_2d(), sampler.next_1d());
        if (!(e.pdf_dir > 0) || !(dot(e.n, e.ray.d) > 0)) continue;
        Vertex lv;
        lv.kind = Kind::Light;
        lv.p = e.p;
        lv.n = e.n;
        lv.p_error = e.p_error;
        lv.light = e.light;
        paths.light.push_back(lv);
        random_walk(ctx, e.ray, Spectrum(1.0f), e.pdf_dir, TransportMode::Importance, sampler, paths.light,
                    max_depth - 1, nullptr);
        // Every full path the two subpaths make by an unoccluded connection of connectible ends.
        for (int s = 1; s <= int(paths.light.size()); ++s)
            for (int t = 2; t <= int(paths.camera.size()); ++t) {
                if (s + t - 1 > max_depth) continue;
                const Vertex &qs = paths.light[s - 1], &pt = paths.camera[t - 1];
                if (!qs.connectible() || !pt.connectible() || !unoccluded(scene, qs, pt)) continue;
                // Only connections that carry light make paths (as connect() requires).
                Spectrum fq = s == 1 ? LightSampler::emitted(lights.light(qs.light), qs.n, normalize(pt.p - qs.p))
                                     : surface_f(qs, paths.light[s - 2].p, pt.p, TransportMode::Importance);
                Spectrum fp = surface_f(pt, paths.camera[t - 2].p, qs.p, TransportMode::Radiance);
                if (is_black(fq) || is_black(fp)) continue;
                std::vector<Vertex> x(paths.light.begin(), paths.light.begin() + s);
                for (int j = t - 1; j >= 0; --j) x.push_back(paths.camera[j]);
                std::vector<float> from_light, from_camera;
                full_path_pdfs(ctx, x, from_light, from_camera);
                int n = int(x.size());
                double sum = 0;
                for (int split = 0; split < n; ++split) {
                    // The strategy joining x[split - 1] and x[split] (split = 0: the camera
                    // path reaches the light; split = n - 1: a camera connection).
                    if (split > 0 && (x[split - 1].delta || x[split].delta)) continue;
                    Subpaths sub;
                    for (int j = 0; j < split; ++j) {
                        sub.light.push_back(x[j]);
                        sub.light.back().pdf_fwd = from_light[j];
                        sub.light.back().pdf_rev = from_camera[j];
                    }
                    for (int j = n - 1; j >= split; --j) {
                        sub.camera.push_back(x[j]);
                        sub.camera.back().pdf_fwd = from_camera[j];
                        sub.camera.back().pdf_rev = from_light[j];
                    }
                    sum += mis_weight(ctx, sub, nullptr, nullptr, split, n - split);
                }
                sums.push_back(float(sum));
            }
    }
    return sums;
}

std::unique_ptr<Integrator> make_bidir_integrator(StrategyFilter filter) {
    return std::make_unique<BidirIntegrator>(filter);
}

}  // namespace fiiray
