// The directional albedo E(mu, alpha) of a microfacet reflector with F = 1 (single scattering,
// height-correlated masking-shadowing) and its cosine-weighted average E_avg(alpha), for the
// multiple-scattering energy compensation of Kulla & Conty (2017, "Revisiting Physically Based
// Shading at Imageworks"). Tabulated at first use, per distribution, by quadrature over the
// visible normals; looked up bilinearly.
//
// The same tables for facets that reflect only part of the light (a dielectric's Fresnel
// reflectance): the albedo of a specular layer, which the layers under it are coupled to
// (the principled material).
#pragma once
#include <functional>
#include "albedo_grid.h"
#include "fiiray/microfacet.h"

namespace fiiray {

// Isotropic alpha; anisotropic surfaces use sqrt(alpha_x alpha_y).
float microfacet_albedo(MicrofacetType type, float alpha, float mu);
float microfacet_average_albedo(MicrofacetType type, float alpha);

// E(mu, alpha) and E_avg(alpha) of a reflector whose facets reflect weight(wo.m) of the light
// they see (weight = 1: the tables above), on the same grids and by the same quadrature, so
// tables of different weights combine linearly without table noise.
class MicrofacetAlbedoTable {
public:
    MicrofacetAlbedoTable(MicrofacetType type, const std::function<float(float)>& weight);
    float albedo(float alpha, float mu) const { return grid_(alpha, mu); }
    float average(float alpha) const { return grid_.average(alpha); }

private:
    AlbedoGrid grid_;
};

// Kulla & Conty's multiple-scattering lobe, f_ms |cos_i|, for both directions above the surface:
//   f_ms = F_ms (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - E_avg)),
//   F_ms = F_avg^2 E_avg / (1 - F_avg (1 - E_avg)),
// with F_avg the reflector's cosine-weighted average Fresnel reflectance. Reciprocal; with F = 1
// it makes the albedo exactly 1.
Spectrum kulla_conty_lobe(MicrofacetType type, float alpha, float mu_o, float mu_i, const Spectrum& f_avg);

}  // namespace fiiray
