// The sheen of cloth and dust: the "Charlie" microfibre distribution of Estevez & Kulla 2017,
// "Production Friendly Microfacet Sheen BRDF",
//   D(m) = (2 + 1/r) sin(theta_m)^(1/r) / (2 pi),
// with the visibility term of Neubelt & Pettineo 2013 ("Crafting a Next-Gen Material Pipeline
// for The Order: 1886", after Ashikhmin et al. 2000's velvet),
//   f = D(h) / (4 (cos_i + cos_o - cos_i cos_o)),
// reciprocal and cheap. It is not Blender 4's sheen (Zeltner et al. 2022's LTC fit of a
// microflake volume), so highlights differ somewhat in shape. Smooth sheen (small r) seen at
// grazing angles would reflect more than it receives (an albedo up to 1.6 at r = 0.05), so the
// lobe is scaled by 1 / max(1, max_mu E(r, mu)), one factor per r: reciprocity and the energy
// bound both hold. r is the sheen roughness, clamped to [0.05, 1].
#pragma once
#include "albedo_grid.h"
#include "fiiray/vec.h"

namespace fiiray {

class SheenLobe {
public:
    static constexpr float kMinRoughness = 0.05f;

    // f |cos_i| for both directions above the surface.
    static float value(float roughness, const Vec3& wo, const Vec3& wi);
    // Its directional albedo, which the layers under the sheen are attenuated by.
    static float albedo(float roughness, float mu);

private:
    static float unscaled(float r, const Vec3& wo, const Vec3& wi);
    static float scale(float roughness);
    struct Table;
    static const Table& table();
};

}  // namespace fiiray
