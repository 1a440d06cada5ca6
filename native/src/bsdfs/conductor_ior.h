// The complex index of refraction of a conductor, as the conductor types take it: a named
// material, or explicit `eta` and `k` colours (Mitsuba 3's conductor and roughconductor
// parameters), plus the tint both types apply.
#pragma once
#include "fiiray/material_types.h"

namespace fiiray {

struct ConductorIor {
    SpectrumInput eta, k;
};

struct ConductorSpecs {
    ParamSpec material, eta, k, tint;
};
const ConductorSpecs& conductor_specs();
ConductorIor read_conductor_ior(const ParamMap& p);

}  // namespace fiiray
