// Metropolis light transport in primary sample space ("pssmlt", Kelemen et al. 2002).
//
// A chain wanders over primary sample space, the random numbers that drive another integrator
// (`path` or `bidir`): each point gives a film position, a camera ray and the integrator's
// contributions (its own and any splats). The chain visits points in proportion to their
// brightness I (the luminance of all their contributions), so each visit deposits its
// contributions divided by I; the image is that times b, the mean of I over uniform points.
// Proposals are deposited with their acceptance probability and the current point with the
// rest (Veach's expected values), which wastes no proposal.
//
// A chunk is a set of independent chains, whole frame, samples [first, first + count): its chains
// make count mutations per pixel between them. Chain seeds derive from (seed, first, chain), so a
// chunk plan renders the same image whichever worker runs which chunk, on any number of threads.
// Each chunk first draws a pool of uniform points, stratified over the film (one per 8
// mutations); chains start at pool points drawn in proportion to their brightness, close to the
// chains' stationary distribution, so no start-up samples are dropped.
//
// b is the pool's mean brightness: the chunk returns the sum and count of its pool's
// brightness, and whoever adds chunks up adds those too, so b's error shrinks as the render
// goes on (a bootstrap computed once would leave a fixed error no number of mutations removes),
// and stratification keeps it far below that of unstratified samples. The result is a splat
// buffer like light tracing's: image = splat * b / samples per pixel.
#pragma once
#include "fiiray/render.h"

namespace fiiray {

// Called by render_chunk for integrator "pssmlt".
ChunkBuffers render_metropolis_chunk(const Scene& scene, const RenderSettings& settings, PixelRect rect,
                                     uint64_t first_sample, uint64_t sample_count, uint64_t seed, int threads,
                                     const std::atomic<bool>* cancel, const ProgressFn& progress);

}  // namespace fiiray
