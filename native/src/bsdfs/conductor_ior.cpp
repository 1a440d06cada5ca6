// Named conductors: the RGB (eta, k) that Mitsuba 3's RGB variants use for the same names, so its
// scenes render alike. Mitsuba reduces each measured spectrum (its data/ior/*.spd files, from
// Palik's Handbook of Optical Constants of Solids via the luxpop.com database) to linear sRGB by
// integrating it, linearly interpolated, against the CIE 1931 2-degree colour matching functions
// over 360-830 nm, converting XYZ to linear sRGB (D65 white, no illuminant weighting) and
// clamping negative components to 0 (mitsuba/core/spectrum.cpp, spectrum_list_to_srgb). The
// values below are what Mitsuba 3.9.1's scalar_rgb variant loads for each name. "none" is Mitsuba's
// default: eta = 0, k = 1, a perfect mirror (F = 1 at every angle).
#include "conductor_ior.h"
#include <stdexcept>

namespace fiiray {
namespace {

struct NamedConductor {
    const char* name;
    Spectrum eta, k;
};

const NamedConductor kConductors[] = {
    {"Ag", {0.155276f, 0.116728f, 0.138388f}, {4.82835f, 3.12222f, 2.1469f}},
    {"Al", {1.6575f, 0.880405f, 0.521244f}, {9.22381f, 6.2695f, 4.837f}},
    {"AlAs", {3.6053f, 3.23294f, 2.21632f}, {0.000679437f, 0.0f, 0.00751271f}},
    {"AlAs_palik", {3.6053f, 3.23294f, 2.21632f}, {0.000679437f, 0.0f, 0.00751271f}},
    {"AlSb", {0.0f, 4.13937f, 4.66925f}, {0.0f, 0.0940091f, 1.30057f}},
    {"AlSb_palik", {0.0f, 4.13937f, 4.66925f}, {0.0f, 0.0940091f, 1.30057f}},
    {"Au", {0.143036f, 0.375307f, 1.44205f}, {3.983f, 2.38556f, 1.60336f}},
    {"Be", {4.18501f, 3.18503f, 2.78406f}, {3.83547f, 3.01012f, 2.86899f}},
    {"Be_palik", {4.18501f, 3.18503f, 2.78406f}, {3.83547f, 3.01012f, 2.86899f}},
    {"Cr", {4.36967f, 2.91651f, 1.6549f}, {5.20655f, 4.23131f, 3.7547f}},
    {"CsI", {2.1449f, 1.70232f, 1.66243f}, {0.0f, 0.0f, 0.0f}},
    {"CsI_palik", {2.1449f, 1.70232f, 1.66243f}, {0.0f, 0.0f, 0.0f}},
    {"Cu", {0.201005f, 0.92375f, 1.10222f}, {3.91326f, 2.45305f, 2.14209f}},
    {"Cu2O", {3.55177f, 2.94987f, 2.75188f}, {0.114207f, 0.193897f, 0.606134f}},
    {"Cu2O_palik", {3.55177f, 2.94987f, 2.75188f}, {0.114207f, 0.193897f, 0.606134f}},
    {"CuO", {3.24754f, 2.44781f, 2.21022f}, {0.52109f, 0.570031f, 0.722179f}},
    {"CuO_palik", {3.24754f, 2.44781f, 2.21022f}, {0.52109f, 0.570031f, 0.722179f}},
    {"Cu_palik", {0.213229f, 0.919715f, 1.10241f}, {3.92187f, 2.45733f, 2.13658f}},
    {"Hg", {2.39894f, 1.44003f, 0.90957f}, {6.32759f, 4.37192f, 3.42176f}},
    {"HgTe", {4.77904f, 3.2312f, 2.6599f}, {1.63161f, 1.58081f, 1.72929f}},
    {"HgTe_palik", {4.77904f, 3.2312f, 2.6599f}, {1.63161f, 1.58081f, 1.72929f}},
    {"Hg_palik", {2.39894f, 1.44003f, 0.90957f}, {6.32759f, 4.37192f, 3.42176f}},
    {"Ir", {3.0863f, 2.08219f, 1.61791f}, {5.59215f, 4.06709f, 3.26731f}},
    {"Ir_palik", {3.0863f, 2.08219f, 1.61791f}, {5.59215f, 4.06709f, 3.26731f}},
    {"K", {0.0640432f, 0.0464098f, 0.0381849f}, {2.1042f, 1.34894f, 0.913126f}},
    {"K_palik", {0.0640432f, 0.0464098f, 0.0381849f}, {2.1042f, 1.34894f, 0.913126f}},
    {"Li", {0.265791f, 0.195618f, 0.220949f}, {3.54015f, 2.31112f, 1.66861f}},
    {"Li_palik", {0.265791f, 0.195618f, 0.220949f}, {3.54015f, 2.31112f, 1.66861f}},
    {"MgO", {2.08958f, 1.65072f, 1.59488f}, {4.3327e-12f, 0.0f, 2.49865e-11f}},
    {"MgO_palik", {2.08958f, 1.65072f, 1.59488f}, {4.3327e-12f, 0.0f, 2.49865e-11f}},
    {"Mo", {4.48397f, 3.52513f, 2.77631f}, {4.11144f, 3.42083f, 3.15061f}},
    {"Mo_palik", {4.48397f, 3.52513f, 2.77631f}, {4.11144f, 3.42083f, 3.15061f}},
    {"Na_palik", {0.0602694f, 0.0561409f, 0.0619884f}, {3.17927f, 2.11249f, 1.57904f}},
    {"Nb", {3.42007f, 2.79009f, 2.39563f}, {3.44139f, 2.73767f, 2.57975f}},
    {"Nb_palik", {3.42007f, 2.79009f, 2.39563f}, {3.44139f, 2.73767f, 2.57975f}},
    {"Ni_palik", {2.3673f, 1.66337f, 1.46708f}, {4.49881f, 3.05015f, 2.34544f}},
    {"Rh", {2.58579f, 1.86022f, 1.55426f}, {6.78226f, 4.70299f, 3.97607f}},
    {"Rh_palik", {2.58579f, 1.86022f, 1.55426f}, {6.78226f, 4.70299f, 3.97607f}},
    {"Se", {4.05831f, 2.84294f, 2.82085f}, {0.75405f, 0.638444f, 0.521808f}},
    {"Se-e", {5.72285f, 4.16574f, 4.08134f}, {0.871136f, 1.10516f, 1.56532f}},
    {"Se-e_palik", {5.72285f, 4.16574f, 4.08134f}, {0.871136f, 1.10516f, 1.56532f}},
    {"Se_palik", {4.05831f, 2.84294f, 2.82085f}, {0.75405f, 0.638444f, 0.521808f}},
    {"SiC", {3.17234f, 2.52597f, 2.47937f}, {7.53766e-07f, 0.0f, 1.01925e-05f}},
    {"SiC_palik", {3.17234f, 2.52597f, 2.47937f}, {7.53766e-07f, 0.0f, 1.01925e-05f}},
    {"SnTe", {4.52425f, 1.98164f, 1.28159f}, {0.0f, 0.0f, 0.0f}},
    {"SnTe_palik", {4.52425f, 1.98164f, 1.28159f}, {0.0f, 0.0f, 0.0f}},
    {"Ta", {2.06272f, 2.39294f, 2.62793f}, {2.40836f, 1.74149f, 1.94703f}},
    {"Ta_palik", {2.06272f, 2.39294f, 2.62793f}, {2.40836f, 1.74149f, 1.94703f}},
    {"Te", {7.39023f, 4.4821f, 2.63711f}, {3.25602f, 3.52706f, 3.29205f}},
    {"Te-e", {7.50891f, 4.29643f, 2.36999f}, {5.58393f, 4.94721f, 3.99759f}},
    {"Te-e_palik", {7.50891f, 4.29643f, 2.36999f}, {5.58393f, 4.94721f, 3.99759f}},
    {"Te_palik", {7.39023f, 4.4821f, 2.63711f}, {3.25602f, 3.52706f, 3.29205f}},
    {"ThF4", {1.83071f, 1.44223f, 1.38765f}, {0.0f, 0.0f, 0.0f}},
    {"ThF4_palik", {1.83071f, 1.44223f, 1.38765f}, {0.0f, 0.0f, 0.0f}},
    {"TiC", {3.70053f, 2.83742f, 2.58229f}, {3.26564f, 2.35159f, 2.17279f}},
    {"TiC_palik", {3.70053f, 2.83742f, 2.58229f}, {3.26564f, 2.35159f, 2.17279f}},
    {"TiN", {1.64845f, 1.15052f, 1.37982f}, {3.36833f, 1.9435f, 1.10207f}},
    {"TiN_palik", {1.64845f, 1.15052f, 1.37982f}, {3.36833f, 1.9435f, 1.10207f}},
    {"TiO2", {3.45661f, 2.80174f, 2.90517f}, {0.000105265f, 0.0f, 0.000652887f}},
    {"TiO2-e", {3.10656f, 2.51317f, 2.58244f}, {2.97516e-05f, 0.0f, 0.000182698f}},
    {"TiO2-e_palik", {3.10656f, 2.51317f, 2.58244f}, {2.97516e-05f, 0.0f, 0.000182698f}},
    {"TiO2_palik", {3.45661f, 2.80174f, 2.90517f}, {0.000105265f, 0.0f, 0.000652887f}},
    {"VC", {3.65757f, 2.75274f, 2.53267f}, {3.0683f, 2.19869f, 1.96319f}},
    {"VC_palik", {3.65757f, 2.75274f, 2.53267f}, {3.0683f, 2.19869f, 1.96319f}},
    {"VN", {2.8656f, 2.11919f, 1.94009f}, {3.03224f, 2.05612f, 1.61631f}},
    {"VN_palik", {2.8656f, 2.11919f, 1.94009f}, {3.03224f, 2.05612f, 1.61631f}},
    {"V_palik", {4.27758f, 3.51295f, 2.76107f}, {3.4913f, 2.88945f, 3.11152f}},
    {"W", {4.37082f, 3.30025f, 2.99841f}, {3.50064f, 2.60487f, 2.27323f}},
    {"a-C", {2.94405f, 2.22714f, 1.96816f}, {0.887465f, 0.799299f, 0.81529f}},
    {"d-C", {2.70872f, 2.31883f, 2.2289f}, {0.0f, 0.0f, 0.0f}},
    {"d-C_palik", {2.70872f, 2.31883f, 2.2289f}, {0.0f, 0.0f, 0.0f}},
};

std::vector<std::string> material_names() {
    std::vector<std::string> names = {"none"};
    for (const NamedConductor& c : kConductors) names.emplace_back(c.name);
    return names;
}

}  // namespace

const ConductorSpecs& conductor_specs() {
    static const ConductorSpecs specs{
        enum_param("material", "none", material_names(),
                   "a measured conductor by Mitsuba's name (its RGB eta and k); none: a perfect mirror "
                   "(F = 1) unless eta and k are given"),
        colour_param("eta", 0.0f, 0.0f, 100.0f, "real part of the index of refraction, per channel")
            .derived("the material's; 0 for none")
            .textured(),
        colour_param("k", 1.0f, 0.0f, 100.0f, "extinction coefficient (imaginary part), per channel")
            .derived("the material's; 1 for none")
            .textured(),
        reflectance_param("specularReflectance", 1.0f, "tint of the reflection (1 for physical realism)").textured(),
    };
    return specs;
}

ConductorIor read_conductor_ior(const ParamMap& p) {
    const ConductorSpecs& s = conductor_specs();
    std::string material = p.choice(s.material);
    if (material != "none") {
        if (p.has(s.eta.name) || p.has(s.k.name))
            throw std::invalid_argument("conductor: give either 'material' or 'eta' and 'k', not both");
        for (const NamedConductor& c : kConductors)
            if (material == c.name) return {c.eta, c.k};
    }
    // Derived specs have no constant default: read through a copy that has Mitsuba's.
    ParamSpec eta = s.eta, k = s.k;
    eta.fallback = Vec3(0.0f);
    k.fallback = Vec3(1.0f);
    return {p.colour_input(eta), p.colour_input(k)};
}

}  // namespace fiiray
