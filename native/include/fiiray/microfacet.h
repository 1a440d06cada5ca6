// Microfacet normal distributions: anisotropic GGX (Trowbridge-Reitz) and Beckmann, in the local
// shading frame (z = macro normal, x = tangent with roughness alpha_x, y with alpha_y).
//
// D(m), Smith's Lambda(w), G1 = 1 / (1 + Lambda) and the height-correlated masking-shadowing
// G2 = 1 / (1 + Lambda(wo) + Lambda(wi)) (Heitz 2014, "Understanding the Masking-Shadowing
// Function in Microfacet-Based BRDFs"). Beckmann's Lambda is the exact erf form, not the rational
// fit Mitsuba uses: only the exact one makes the visible-normal density below integrate to one,
// which the chi-square tests check.
//
// Sampling: the distribution of visible normals D_w(m) = G1(w) max(0, w.m) D(m) / cos(w) (Heitz &
// d'Eon 2014), drawn in the configuration stretched to alpha = 1, where both distributions are
// shape-invariant. GGX draws it from a spherical cap (Dupuy & Benyoub 2023, "Sampling Visible GGX
// Normals with Spherical Caps"); Beckmann draws the visible slopes by inverting their CDF
// (Heitz & d'Eon 2014; a bracketed Newton iteration, continuous in the random numbers as Jakob's
// 2014 note asks, so QMC and Metropolis mutations see no seams). Or, when visible sampling is off,
// the full distribution D(m) cos(theta_m) (Walter et al. 2007).
//
// Roughness is clamped to >= 1e-4 as pbrt and Mitsuba do: below it float D overflows its range of
// meaning, and such surfaces are near-specular (the smooth types model alpha = 0 exactly).
#pragma once
#include <cmath>
#include "fiiray/texture.h"
#include "fiiray/vec.h"

namespace fiiray {

enum class MicrofacetType { Beckmann, GGX };

class Microfacet {
public:
    static constexpr float kMinAlpha = 1e-4f;
    // Directions closer to the horizon than this cosine scatter nothing: there products of
    // cosines and near-specular densities leave float's range (inf, or albedos in the
    // thousands at cos = 1e-38), and the light they carry is negligible.
    static constexpr float kMinCos = 1e-6f;

    // separable: masking-shadowing G1(wo) G1(wi), as Mitsuba computes it, instead of the
    // height-correlated form (which the microfacet model derives and which is a little brighter).
    Microfacet(MicrofacetType type, float alpha_x, float alpha_y, bool separable = false)
        : type_(type), ax_(std::max(alpha_x, kMinAlpha)), ay_(std::max(alpha_y, kMinAlpha)), separable_(separable) {}

    MicrofacetType type() const { return type_; }
    float alpha_x() const { return ax_; }
    float alpha_y() const { return ay_; }

    // Density of micro-normals per projected macro-surface area: integral of D(m) cos(theta_m) = 1.
    float D(const Vec3& m) const;
    // Smith's Lambda for a direction on either side (it depends on |tan theta| only); +inf at 90 degrees.
    float lambda(const Vec3& w) const;
    float G1(const Vec3& w) const { return 1 / (1 + lambda(w)); }
    float G2(const Vec3& wo, const Vec3& wi) const {
        return separable_ ? G1(wo) * G1(wi) : 1 / (1 + lambda(wo) + lambda(wi));
    }

    // Density over m of the normals seen from w: G1(w) |w.m| D(m) / |cos w|. The caller keeps m
    // on the side w sees (w.m of the sign of w.z); w below the surface sees the normals -w sees.
    float visible_pdf(const Vec3& w, const Vec3& m) const;
    // A normal m (upper hemisphere) distributed by visible_pdf(w, .).
    Vec3 sample_visible(const Vec3& w, Vec2 u) const;

    // D(m) cos(theta_m) and its sampler, for sampleVisible = false.
    float full_pdf(const Vec3& m) const { return m.z > 0 ? D(m) * m.z : 0; }
    Vec3 sample_full(Vec2 u) const;

    // The sampler a material chose and its density.
    Vec3 sample(bool visible, const Vec3& w, Vec2 u) const { return visible ? sample_visible(w, u) : sample_full(u); }
    float pdf(bool visible, const Vec3& w, const Vec3& m) const { return visible ? visible_pdf(w, m) : full_pdf(m); }

private:
    // (alpha_x w_x)^2 + (alpha_y w_y)^2 over w_z^2: alpha tan(theta) squared along w's azimuth.
    float alpha_tan2(const Vec3& w) const;
    MicrofacetType type_;
    float ax_, ay_;
    bool separable_;
};

// A material's roughness: inputs that may vary over the surface, and the sampling choice.
struct MicrofacetRoughness {
    FloatInput alpha_u, alpha_v;
    MicrofacetType type = MicrofacetType::Beckmann;
    bool sample_visible = true;
    bool isotropic = true;  // alpha_v is alpha_u: read once
    bool separable = false;  // Mitsuba's G1 G1 shadowing
    // The distribution at a shading point.
    Microfacet at(const TextureEvalContext& tex) const {
        float au = alpha_u.eval(tex);
        return {type, au, isotropic ? au : alpha_v.eval(tex), separable};
    }
};

}  // namespace fiiray
