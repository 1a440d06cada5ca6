// The light types scene descriptions name ("point", "spot", "directional"), each declared once
// beside its implementation (src/lights/light_*.cpp). Environments and emissive meshes are set
// up by the scene builder and need no declaration here.
#pragma once
#include <memory>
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

// Every light type, in the order the docs list them.
const std::vector<const DeclaredLight*>& light_types();

// Parameters several types share.
ParamSpec light_position_param();
ParamSpec intensity_param();
// An optional vector: when missing, derived as `how` says.
ParamSpec optional_vector_param(std::string name, std::string doc, std::string how);

}  // namespace fiiray
