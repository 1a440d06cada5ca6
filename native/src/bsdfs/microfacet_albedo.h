// The directional albedo E(mu, alpha) of a microfacet reflector with F = 1 (single scattering,
// height-correlated masking-shadowing) and its cosine-weighted average E_avg(alpha), for the
// multiple-scattering energy compensation of Kulla & Conty (2017, "Revisiting Physically Based
// Shading at Imageworks"). Tabulated at first use, per distribution, by quadrature over the
// visible normals; looked up bilinearly.
#pragma once
#include "fiiray/microfacet.h"

namespace fiiray {

// Isotropic alpha; anisotropic surfaces use sqrt(alpha_x alpha_y).
float microfacet_albedo(MicrofacetType type, float alpha, float mu);
float microfacet_average_albedo(MicrofacetType type, float alpha);

}  // namespace fiiray
