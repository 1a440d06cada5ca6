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
};

// "path": next-event estimation with MIS. "simple": the original's pure path tracer.
std::unique_ptr<Integrator> make_path_integrator(bool next_event_estimation);
std::unique_ptr<Integrator> make_integrator(const std::string& name);

}  // namespace fiiray
