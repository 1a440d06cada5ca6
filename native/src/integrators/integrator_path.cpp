// Unidirectional path tracing. With next-event estimation every non-delta vertex also samples a
// point on a light, and light and BSDF sampling are combined by the power heuristic. Without it
// (the original "simple" integrator) light is gathered only when a path hits an emitter.
#include <stdexcept>
#include "fiiray/integrator.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class PathIntegrator final : public Integrator {
public:
    explicit PathIntegrator(bool nee) : nee_(nee) {}

    Spectrum li(const RenderContext& ctx, const Ray& primary, Sampler& sampler, SplatSink*) const override {
        const Scene& scene = ctx.scene;
        const LightSampler& lights = scene.lights();
        const bool use_nee = nee_ && !lights.empty();
        Spectrum radiance, beta(1.0f);
        float eta_scale = 1;      // radiance compression by refraction, undone for Russian roulette
        bool after_delta = true;  // the previous bounce could not have been found by light sampling
        float prev_pdf = 0;
        Vec3 prev_p;
        Ray ray = primary;
        if (ctx.max_depth == 0) return radiance;

        for (int depth = 1;; ++depth) {
            Hit hit;
            if (!scene.intersect(ray, hit)) {
                radiance += beta * scene.environment();
                break;
            }
            SurfaceInteraction si = scene.interaction(ray, hit);
            Vec3 wo_world = -ray.d;  // unit: cameras and BSDF samples give unit directions
            const Material& mat = *si.material;
            if (si.light >= 0) {
                const AreaLight& light = lights.light(si.light);
                Spectrum le = LightSampler::emitted(light, si.ng, wo_world);
                if (!is_black(le)) {
                    float w = 1;
                    if (use_nee && !after_delta) {
                        float pdf_light = LightSampler::solid_angle_pdf(light.pdf_area, length_squared(si.p - prev_p),
                                                                        std::fabs(dot(si.ng, wo_world)));
                        w = power_heuristic(prev_pdf, pdf_light);
                    }
                    radiance += beta * le * w;
                }
            }
            if (ctx.max_depth > 0 && depth >= ctx.max_depth) break;

            const BSDF& bsdf = *mat.bsdf;
            BSDFContext bctx{TransportMode::Radiance, si.uv};
            Vec3 wo = si.shading.to_local(wo_world);
            // Seen from a side the shading normal disagrees with: no consistent reflection exists.
            if (!consistent_side(si, wo_world, wo)) break;
            if (use_nee && !bsdf.is_delta()) radiance += beta * direct_light(scene, si, bsdf, bctx, wo, sampler);

            std::optional<Bounce> bounce = sample_bounce(si, bsdf, bctx, wo, sampler);
            if (!bounce) break;
            const BSDFSample& bs = bounce->sample;
            beta *= bs.weight;
            eta_scale *= bs.eta * bs.eta;
            after_delta = bs.delta;
            prev_pdf = bs.pdf;
            prev_p = si.p;
            ray = spawn_ray(si.p, si.p_error, si.ng, bounce->wi_world);
            if (depth >= kRouletteDepth && !survives_roulette(beta, eta_scale, sampler)) break;
            if (is_black(beta)) break;
        }
        return radiance;
    }

private:
    Spectrum direct_light(const Scene& scene, const SurfaceInteraction& si, const BSDF& bsdf, const BSDFContext& bctx,
                          const Vec3& wo, Sampler& sampler) const {
        double u_pick = fine_uniform(sampler.next_2d());
        Vec2 u_point = sampler.next_2d();
        LightSample ls = scene.lights().sample(u_pick, u_point);
        Vec3 d = ls.p - si.p;
        float dist2 = length_squared(d);
        if (!(dist2 > 0)) return {};
        Vec3 wi_world = d / std::sqrt(dist2);
        float cos_light = dot(ls.n, -wi_world);
        Spectrum le = LightSampler::emitted(scene.lights().light(ls.light), ls.n, -wi_world);
        if (is_black(le) || cos_light == 0) return {};
        Vec3 wi = si.shading.to_local(wi_world);
        if (!consistent_side(si, wi_world, wi)) return {};
        Spectrum f = bsdf.eval(bctx, wo, wi);
        if (is_black(f)) return {};
        if (scene.occluded(spawn_ray_to(si.p, si.p_error, si.ng, ls.p, ls.p_error, ls.n))) return {};
        float pdf_light = LightSampler::solid_angle_pdf(ls.pdf_area, dist2, std::fabs(cos_light));
        float w = power_heuristic(pdf_light, bsdf.pdf(bctx, wo, wi));
        return f * le * (w / pdf_light);
    }

    bool nee_;
};

}  // namespace

std::unique_ptr<Integrator> make_path_integrator(bool next_event_estimation) {
    return std::make_unique<PathIntegrator>(next_event_estimation);
}

std::unique_ptr<Integrator> make_integrator(const std::string& name, StrategyFilter filter) {
    if (name == "path") return make_path_integrator(true);
    if (name == "simple") return make_path_integrator(false);
    if (name == "light") return make_light_integrator();
    if (name == "bidir") return make_bidir_integrator(filter);
    throw std::invalid_argument("unknown integrator '" + name + "'; use one of: path, simple, light, bidir");
}

}  // namespace fiiray
