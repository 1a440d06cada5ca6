// Factories of the lights the scene builder makes itself (one implementation per file in
// src/lights/); the types scene files declare by name are in light_types.h.
#pragma once
#include <memory>
#include <vector>
#include "fiiray/light.h"
#include "fiiray/params.h"

namespace fiiray {

// Where a textured or cut-out emitter's triangle looks its radiance and opacity up: the uvs and
// object-space points of its vertices.
struct EmitterSurface {
    FloatInput opacity{1.0f};
    Vec2 uv[3];
    Vec3 p_object[3];
};

// One triangle of an emissive mesh instance, in world space, emitting `radiance` from its front
// (winding-order) side, or from both. `error` bounds the vertices' error (from the transform).
// `surface` is needed when the radiance is a texture or the material a cut-out.
std::shared_ptr<Light> make_triangle_light(const Vec3& v0, const Vec3& v1, const Vec3& v2, const Vec3& error,
                                           SpectrumInput radiance, bool two_sided,
                                           std::shared_ptr<const EmitterSurface> surface = nullptr);

// A uniform environment of the given radiance.
std::shared_ptr<Light> make_constant_environment(Spectrum radiance);

// A lat-long (equirectangular) environment image: `rgb` holds height rows of width linear RGB
// texels, row 0 at the top (+z), shared by every scene made from it. `to_world` orients the map
// (its rotation part is used). rows_at_poles: Mitsuba's row placement (light_image.cpp).
std::shared_ptr<Light> make_image_environment(std::shared_ptr<const std::vector<float>> rgb, int width, int height,
                                              float scale, const Transform& to_world, bool rows_at_poles = false);
// Throws unless the texels and scale make a valid environment (positive somewhere, finite, >= 0).
void check_environment_image(const std::vector<float>& rgb, int width, int height, float scale);

}  // namespace fiiray
