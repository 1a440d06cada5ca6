// The roughness parameters the microfacet types share, named as Mitsuba 3 names them (in
// camelCase): `alpha`, and `alphaU` / `alphaV` for anisotropic surfaces (each defaults to
// alpha), `distribution` and `sampleVisible`.
#pragma once
#include "fiiray/material_types.h"
#include "fiiray/microfacet.h"

namespace fiiray {

struct RoughnessSpecs {
    ParamSpec alpha, alpha_u, alpha_v, distribution, sample_visible, shadowing;
};
// textured: alpha may vary over the surface (not for roughplastic, which tabulates per alpha).
const RoughnessSpecs& roughness_specs(bool textured);

MicrofacetRoughness read_roughness(const ParamMap& p, const RoughnessSpecs& specs);

}  // namespace fiiray
