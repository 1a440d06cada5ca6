// The light types scene descriptions name ("point", "spot", "directional"), each declared once
// beside its implementation (src/lights/light_*.cpp). Environments and emissive meshes are set
// up by the scene builder and need no declaration here.
#pragma once
#include <cmath>
#include <memory>
#include <optional>
#include <vector>
#include "fiiray/light.h"
#include "fiiray/param_schema.h"
#include "fiiray/params.h"

namespace fiiray {

using LightFactory = std::shared_ptr<Light> (*)(const ParamMap& params);
using DeclaredLight = DeclaredType<LightFactory>;

const DeclaredLight& point_light();        // light_point.cpp
const DeclaredLight& spot_light();         // light_spot.cpp
const DeclaredLight& directional_light();  // light_directional.cpp
const DeclaredLight& projector_light();    // light_projector.cpp

// Every light type, in the order the docs list them.
const std::vector<const DeclaredLight*>& light_types();

// Light arriving at ctx.p from a point lamp at `position`; `intensity(w)` is its radiant
// intensity toward unit direction w (away from the lamp). Nothing where that is black or the
// two points coincide.
template <class Intensity>
std::optional<LightLiSample> point_lamp_li(const Vec3& position, const LightSampleContext& ctx,
                                           const Intensity& intensity) {
    Vec3 d = position - ctx.p;
    float dist2 = length_squared(d);
    if (!(dist2 > 0)) return std::nullopt;
    Vec3 wi = d / std::sqrt(dist2);
    Spectrum i = intensity(-wi);
    if (is_black(i)) return std::nullopt;
    LightLiSample s;
    s.wi = wi;
    s.radiance = i / dist2;
    s.pdf = 1;
    s.p = position;
    return s;
}

// Parameters several types share.
ParamSpec light_position_param();
ParamSpec intensity_param();
// An optional vector: when missing, derived as `how` says.
ParamSpec optional_vector_param(std::string name, std::string doc, std::string how);

// A lamp that points (lamp_aim.cpp): `direction` or `target`, and `up` for its image. The frame
// is as seen from the lamp: s to the right, t up, n along the axis. `lamp` names it in errors.
const ParamSpec& aim_direction_param();
const ParamSpec& aim_target_param();
const ParamSpec& aim_up_param();
Frame lamp_aim(const ParamMap& p, const Vec3& position, const std::string& lamp);

}  // namespace fiiray
