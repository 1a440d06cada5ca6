#include "microfacet_params.h"

namespace fiiray {

const RoughnessSpecs& roughness_specs(bool textured) {
    auto make = [](bool tex) {
        ParamSpec alpha = number_param("alpha", 0.1, 0.0, 1.0,
                                       "roughness: the distribution's alpha (Beckmann: RMS slope; GGX: "
                                       "Trowbridge-Reitz width); clamped to >= 1e-4");
        ParamSpec u = number_param("alphaU", 0.1, 0.0, 1.0, "roughness along the tangent (anisotropic)")
                          .derived("alpha");
        ParamSpec v = number_param("alphaV", 0.1, 0.0, 1.0, "roughness along the bitangent (anisotropic)")
                          .derived("alpha");
        if (tex) {
            alpha = alpha.textured();
            u = u.textured();
            v = v.textured();
        }
        return RoughnessSpecs{
            alpha, u, v,
            enum_param("distribution", "beckmann", {"beckmann", "ggx"}, "microfacet normal distribution"),
            bool_param("sampleVisible", true,
                       "sample the visible normals (less noise) rather than the whole distribution"),
            enum_param("shadowing", "correlated", {"correlated", "separable"},
                       "masking-shadowing: height-correlated (the microfacet model's) or separable G1 G1 "
                       "(Mitsuba's; a little darker at grazing angles)")};
    };
    static const RoughnessSpecs with_textures = make(true), constant = make(false);
    return textured ? with_textures : constant;
}

MicrofacetRoughness read_roughness(const ParamMap& p, const RoughnessSpecs& s) {
    MicrofacetRoughness r;
    r.type = p.choice(s.distribution) == "ggx" ? MicrofacetType::GGX : MicrofacetType::Beckmann;
    r.sample_visible = p.flag(s.sample_visible);
    r.separable = p.choice(s.shadowing) == "separable";
    // alphaU and alphaV default to alpha: either alone makes the surface anisotropic.
    bool u = p.has(s.alpha_u.name), v = p.has(s.alpha_v.name);
    FloatInput alpha = p.number_input(s.alpha);
    r.alpha_u = u ? p.number_input(s.alpha_u) : alpha;
    r.alpha_v = v ? p.number_input(s.alpha_v) : alpha;
    r.isotropic = !u && !v;
    return r;
}

}  // namespace fiiray
