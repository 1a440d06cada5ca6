// Light tracing (particle tracing): paths start on lights, and every vertex is connected to the
// camera, splatting its contribution on whatever pixel it lands. Good for caustics seen on
// diffuse surfaces. Every light type starts light paths (lights at infinity from a disk covering
// the scene); lights at infinity reach the image directly only where camera rays escape.
//
// Shading normals are made adjoint-consistent with Veach's correction (thesis, section 5.3):
// importance transport through a vertex is scaled by |wo.ns| |wi.ng| / (|wo.ng| |wi.ns|).
#include "fiiray/integrator.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

float adjoint_correction(const SurfaceInteraction& si, const Vec3& wo, const Vec3& wi) {
    const Vec3& ns = si.shading.n;
    float denom = std::fabs(dot(wo, si.ng)) * std::fabs(dot(wi, ns));
    return denom > 0 ? std::fabs(dot(wo, ns)) * std::fabs(dot(wi, si.ng)) / denom : 0.0f;
}

// An unoccluded segment from a surface point to the camera's lens point.
bool sees_camera(const Scene& scene, const Vec3& p, const Vec3& p_error, const Vec3& ng, const CameraConnection& c) {
    Vec3 o = offset_ray_origin(p, p_error, ng, c.wi);
    return !scene.occluded({o, c.p_lens - o, 1.0f - 1e-4f});
}

class LightIntegrator final : public Integrator {
public:
    bool splats() const override { return true; }

    Spectrum li(const RenderContext& ctx, const Ray& primary, Sampler& sampler, SplatSink* splats) const override {
        const Scene& scene = ctx.scene;
        // Camera rays see lights at infinity directly; everything else arrives as splats.
        Spectrum direct;
        if (!scene.infinite_lights().empty() && ctx.max_depth != 0) {
            Hit hit;
            if (!scene.intersect(primary, hit))
                for (int i : scene.infinite_lights()) direct += scene.light(i).le(primary.d);
        }
        const LightSampler& lights = scene.light_sampler();
        if (!splats || lights.empty() || ctx.max_depth == 0) return direct;

        SampledLight chosen = lights.sample(fine_uniform(sampler.next_2d()));
        Vec2 u_point = sampler.next_2d(), u_dir = sampler.next_2d();
        float u_side = sampler.next_1d();
        const Light& light = scene.light(chosen.light);
        std::optional<LightLeSample> e = light.sample_le({chosen.u_rest, u_point}, u_dir, u_side);
        Vec2 u_lens = sampler.next_2d();
        if (!e || !(e->pdf_pos > 0) || !(e->pdf_dir > 0)) return direct;
        // Lights without a surface (points, the disk of a light at infinity) have no cosine.
        float cos_dir = is_black(e->n) ? 1.0f : dot(e->n, e->ray.d);
        if (!(cos_dir > 0)) return direct;
        const float pdf_pos = chosen.pmf * e->pdf_pos;

        // The light point itself, seen by the camera (a path of one segment): area lights only,
        // the others cannot be seen at a point.
        if (light.type() == LightType::Area) {
            if (auto c = ctx.camera.connect(e->p, u_lens)) {
                float cos_light = dot(e->n, c->wi);
                if (cos_light > 0 && sees_camera(scene, e->p, e->p_error, e->n, *c))
                    splats->splat(c->ndc, e->radiance * c->importance * (cos_light / pdf_pos));
            }
        }

        // Importance transport does not compress at refraction, so beta needs no eta scale.
        Spectrum beta = e->radiance * (cos_dir / (pdf_pos * e->pdf_dir));
        Ray ray = e->ray;
        for (int depth = 1; ctx.max_depth < 0 || depth < ctx.max_depth; ++depth) {
            Hit hit;
            if (!scene.intersect(ray, hit)) break;
            SurfaceInteraction si = scene.interaction(ray, hit);
            const BSDF& bsdf = *si.material->bsdf;
            BSDFContext bctx = si.bsdf_context(TransportMode::Importance);
            Vec3 wo_world = -ray.d / length(ray.d);
            Vec3 wo = si.shading.to_local(wo_world);
            if (!consistent_side(si, wo_world, wo)) break;

            // Connect this vertex to the camera: a path of depth + 1 segments.
            if (!bsdf.is_delta()) {
                if (auto c = ctx.camera.connect(si.p, sampler.next_2d())) {
                    Vec3 wi = si.shading.to_local(c->wi);
                    if (consistent_side(si, c->wi, wi)) {
                        Spectrum f = bsdf.eval(bctx, wo, wi) * adjoint_correction(si, wo_world, c->wi);
                        if (!is_black(f) && sees_camera(scene, si.p, si.p_error, si.ng, *c))
                            splats->splat(c->ndc, beta * f * c->importance);
                    }
                }
            }

            std::optional<Bounce> bounce = sample_bounce(si, bsdf, bctx, wo, sampler);
            if (!bounce) break;
            beta *= bounce->sample.weight * adjoint_correction(si, wo_world, bounce->wi_world);
            ray = spawn_ray(si.p, si.p_error, si.ng, bounce->wi_world);
            if (depth >= kRouletteDepth && !survives_roulette(beta, 1.0f, sampler)) break;
            if (is_black(beta)) break;
        }
        return direct;
    }
};

}  // namespace

std::unique_ptr<Integrator> make_light_integrator() { return std::make_unique<LightIntegrator>(); }

}  // namespace fiiray
