// Factories for every BSDF; each implementation lives in its own src/bsdfs/bsdf_*.cpp.
#pragma once
#include "fiiray/bsdf.h"
#include "fiiray/microfacet.h"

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
// Conductors: complex index of refraction eta + i k per channel, tinted. Smooth: a delta mirror.
BSDFPtr make_conductor(const SpectrumInput& eta, const SpectrumInput& k, const SpectrumInput& tint);
// Rough: microfacet reflection, with Kulla-Conty multiple-scattering compensation if asked.
BSDFPtr make_rough_conductor(const MicrofacetRoughness& roughness, const SpectrumInput& eta, const SpectrumInput& k,
                             const SpectrumInput& tint, bool energy_compensation);
// Rough dielectric interface (Walter et al. 2007): microfacet reflection and refraction.
BSDFPtr make_rough_dielectric(const MicrofacetRoughness& roughness, float ior, const SpectrumInput& reflect_tint,
                              const SpectrumInput& transmit_tint);
// Thin smooth dielectric sheet: reflection and straight-through transmission, interreflections summed.
BSDFPtr make_thin_dielectric(float ior, const SpectrumInput& reflect_tint, const SpectrumInput& transmit_tint);
// Mitsuba's plastic: a diffuse base under a smooth dielectric coat, internal reflections accounted.
BSDFPtr make_plastic(float ior, const SpectrumInput& diffuse, const SpectrumInput& specular, bool nonlinear);
// Mitsuba's roughplastic: the same under an isotropic rough coat.
// separable: Mitsuba's G1 G1 shadowing (microfacet.h).
BSDFPtr make_rough_plastic(MicrofacetType type, float alpha, bool sample_visible, bool separable, float ior,
                           const SpectrumInput& diffuse, const SpectrumInput& specular, bool nonlinear);
// Black surface, used under emitters.
BSDFPtr make_black();

}  // namespace fiiray
