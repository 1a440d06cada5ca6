// The material types scene descriptions name, each declared once beside its BSDF
// (src/bsdfs/bsdf_*.cpp; the emitter, which has no BSDF of its own, in src/scene/material.cpp).
#pragma once
#include <vector>
#include "fiiray/material.h"
#include "fiiray/param_schema.h"

namespace fiiray {

// earlier: the materials built before this one, which mixtures refer to by index.
using MaterialFactory = Material (*)(const ParamMap& params, const std::vector<Material>& earlier);
using MaterialType = DeclaredType<MaterialFactory>;

const MaterialType& diffuse_material();          // bsdf_lambert.cpp
const MaterialType& oren_nayar_material();       // bsdf_oren_nayar.cpp
const MaterialType& perfect_specular_material(); // bsdf_mirror.cpp
const MaterialType& glass_material();            // bsdf_dielectric.cpp
const MaterialType& specular_material();         // bsdf_fresnel_coat.cpp
const MaterialType& phong_material();            // bsdf_blinn_phong.cpp
const MaterialType& conductor_material();        // bsdf_conductor.cpp
const MaterialType& rough_conductor_material();  // bsdf_rough_conductor.cpp
const MaterialType& rough_dielectric_material(); // bsdf_rough_dielectric.cpp
const MaterialType& thin_dielectric_material();  // bsdf_thin_dielectric.cpp
const MaterialType& plastic_material();          // bsdf_plastic.cpp
const MaterialType& rough_plastic_material();    // bsdf_rough_plastic.cpp
const MaterialType& principled_material();       // bsdf_principled.cpp
const MaterialType& emitter_material();          // material.cpp
const MaterialType& mix_material();              // bsdf_mix.cpp
const MaterialType& fresnel_mix_material();      // bsdf_mix.cpp
const MaterialType& normal_map_material();       // bsdf_normal_map.cpp
const MaterialType& bump_map_material();         // bsdf_bump_map.cpp
const MaterialType& mask_material();             // material_mask.cpp

// A material that reflects by `bsdf` and emits nothing: what most factories return.
inline Material reflector(BSDFPtr bsdf) {
    Material m;
    m.bsdf = std::move(bsdf);
    return m;
}

// The BSDF of an earlier material that wraps or mixes it, which may not emit.
BSDFPtr nested_bsdf(const ParamMap& p, const ParamSpec& spec, const std::vector<Material>& earlier);

// Every material type, in the order the docs list them.
const std::vector<const MaterialType*>& material_types();

// Parameters several types share. Reflectances above 1 would create energy; they are rejected,
// not clamped.
ParamSpec reflectance_param(std::string name, float fallback, std::string doc);
ParamSpec ior_param(std::string doc);

}  // namespace fiiray
