// The integrator interface: estimates the radiance arriving along one primary ray.
//
// Integrators that connect light paths to the camera (light tracing, bidirectional) also deposit
// contributions on arbitrary pixels through a SplatSink; Metropolis drives any integrator through
// its own Sampler. The render loop never knows which integrator it runs.
#pragma once
#include <memory>
#include <string>
#include "fiiray/camera.h"
#include "fiiray/ray.h"
#include "fiiray/sampler.h"
#include "fiiray/scene.h"

namespace fiiray {
// A direction leaves through the side of the surface that the shading frame says it does.
// Directions the two normals disagree about would leak light through the surface.
inline bool consistent_side(const SurfaceInteraction& si, const Vec3& w_world, const Vec3& w_local) {
    return dot(si.ng, w_world) * w_local.z > 0;
}
}  // namespace fiiray

namespace fiiray {

struct RenderContext {
    const Scene& scene;
    const Camera& camera;
    int width, height;
    int max_depth;  // longest path in segments (1: emitters seen directly); < 0: unbounded
};

class SplatSink {
public:
    virtual ~SplatSink() = default;
    virtual void splat(Vec2 ndc, const Spectrum& value) = 0;
};

class Integrator {
public:
    virtual ~Integrator() = default;
    virtual Spectrum li(const RenderContext& ctx, const Ray& primary, Sampler& sampler, SplatSink* splats) const = 0;
    // Whether li() deposits contributions through the SplatSink (they are then divided by the
    // samples per pixel, where li()'s return value is divided by the filter weight).
    virtual bool splats() const { return false; }
};

// "path": next-event estimation with MIS. "simple": the original's pure path tracer.
std::unique_ptr<Integrator> make_path_integrator(bool next_event_estimation);
// "light": paths start on lights and every vertex connects to the camera.
std::unique_ptr<Integrator> make_light_integrator();
std::unique_ptr<Integrator> make_integrator(const std::string& name);

}  // namespace fiiray
