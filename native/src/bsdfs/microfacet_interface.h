// A rough dielectric interface's geometry, after Walter et al. 2007, "Microfacet Models for
// Refraction through Rough Surfaces": the microfacet normal of a pair of directions (the
// generalised half vector wo + eta' wi, eta' the ior ratio across), the Jacobian from that normal
// to wi, and refraction about a normal. Every lobe that reflects or refracts at facets
// (roughdielectric, the principled material's transmission) composes its value and density
// from these, each with its own Fresnel weights:
//   f |cos_i| = weight * D(m) G2 |wo.m| J / |cos_o|   (/ eta'^2 when radiance refracts)
//   pdf       = P(lobe | m) * pdf_visible(m) * J
// with J = 1 / (4 |wo.m|) for reflection and |wi.m| / (wi.m + wo.m / eta')^2 for refraction.
#pragma once
#include <optional>
#include "fiiray/bsdf.h"
#include "fiiray/microfacet.h"

namespace fiiray {

struct InterfacePair {
    Vec3 m;              // the microfacet normal, upper hemisphere
    float etap = 1;      // ior of the side entered over the side left; 1 for reflection
    float cos_om = 0, cos_im = 0;
    float jacobian = 0;  // d omega_m / d omega_i
    bool reflection() const { return etap == 1; }
};

// The facet normal that scatters wo into wi across an interface whose inside (z < 0) has the
// relative ior eta; nullopt where none is physical (a direction on the wrong side of its facet).
inline std::optional<InterfacePair> interface_pair(const Vec3& wo, const Vec3& wi, float eta) {
    if (wo.z == 0 || wi.z == 0) return std::nullopt;
    InterfacePair p;
    bool reflect = wo.z * wi.z > 0;
    p.etap = reflect ? 1 : (wo.z > 0 ? eta : 1 / eta);
    Vec3 m = wi * p.etap + wo;
    float len2 = length_squared(m);
    if (!(len2 > 0)) return std::nullopt;
    m = m / std::sqrt(len2);
    if (m.z < 0) m = -m;
    p.m = m;
    p.cos_om = dot(wo, m);
    p.cos_im = dot(wi, m);
    // Both directions on the sides of the microfacet their macro sides imply.
    if (!(p.cos_im * wi.z > 0 && p.cos_om * wo.z > 0)) return std::nullopt;
    if (reflect) {
        p.jacobian = 1 / (4 * std::fabs(p.cos_om));
    } else {
        float denom = p.cos_im + p.cos_om / p.etap;
        p.jacobian = std::fabs(p.cos_im) / (denom * denom);
    }
    if (!std::isfinite(p.jacobian)) return std::nullopt;
    return p;
}

// f |cos_i| of the pair with a Fresnel weight of 1. Radiance refracted into a denser side is
// compressed into a narrower cone: scaled by 1 / eta'^2 (not so for importance).
inline float interface_value(const Microfacet& mf, const InterfacePair& p, const Vec3& wo, const Vec3& wi,
                             TransportMode mode) {
    float v = mf.D(p.m) * mf.G2(wo, wi) * std::fabs(p.cos_om) * p.jacobian / std::fabs(wo.z);
    if (!p.reflection() && mode == TransportMode::Radiance) v /= p.etap * p.etap;
    return v;
}

// wo refracted through the facet m (wo on either side), and the ior ratio crossed; nullopt under
// total internal reflection.
inline std::optional<Vec3> refract_about(const Vec3& wo, const Vec3& m, float eta, float& etap) {
    float cos_om = dot(wo, m);
    etap = cos_om > 0 ? eta : 1 / eta;
    Vec3 n = cos_om > 0 ? m : -m;
    float c = std::fabs(cos_om);
    float sin2_t = (1 - c * c) / (etap * etap);
    if (sin2_t >= 1) return std::nullopt;
    return -wo / etap + n * (c / etap - std::sqrt(1 - sin2_t));
}

}  // namespace fiiray
