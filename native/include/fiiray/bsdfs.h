// Factories for every BSDF; each implementation lives in its own src/bsdfs/bsdf_*.cpp.
#pragma once
#include "fiiray/bsdf.h"

namespace fiiray {

BSDFPtr make_lambert(const SpectrumInput& reflectance);
BSDFPtr make_oren_nayar(const SpectrumInput& reflectance, float sigma_radians);
BSDFPtr make_mirror(const SpectrumInput& tint);
BSDFPtr make_dielectric(const SpectrumInput& tint, float ior);
// Diffuse base under a smooth Fresnel-weighted mirror coat (the original's SpecularBRDF).
BSDFPtr make_fresnel_coat(const SpectrumInput& diffuse, const SpectrumInput& specular, float ior);
// Energy-bounded Blinn-Phong lobe; metal: the pure lobe tinted by `specular`; otherwise plastic:
// the lobe (Fresnel-weighted) over a diffuse base.
BSDFPtr make_blinn_phong(const SpectrumInput& diffuse, const SpectrumInput& specular, float exponent, float ior,
                         bool metal);
// Mixture by a ratio (a constant or a texture): `ratio` is the weight of a.
BSDFPtr make_mix(BSDFPtr a, BSDFPtr b, const FloatInput& ratio);
// Mixture weighted by the Fresnel reflectance at the outgoing direction: F for a, 1 - F for b.
BSDFPtr make_fresnel_mix(BSDFPtr a, BSDFPtr b, float ior);
// Black surface, used under emitters.
BSDFPtr make_black();

}  // namespace fiiray
