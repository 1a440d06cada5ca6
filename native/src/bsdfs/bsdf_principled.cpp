// The principled material, modelled on Blender 4's Principled BSDF (itself after the OpenPBR
// Surface specification, Andersson et al. 2024): a base that mixes a metal, an opaque dielectric
// (a specular layer over a diffuse base) and a transmitting dielectric, under a coat, under a
// sheen. In the local frame, with wo above the surface (see "sides"):
//
//   f = f_sheen + S(mu_o) S(mu_i) [ f_coat + A(mu_o) A(mu_i) K(mu_o, mu_i) f_base ]
//   f_base = metallic f_metal + (1 - metallic) [ (1 - transmission) f_dielectric + transmission f_glass ]
//
// - f_metal: GGX reflection with the F82-tint Fresnel (base colour = F0, specular tint = the edge
//   colour; fresnel_f82.h) and Kulla & Conty's multiple-scattering lobe (2017, "Revisiting
//   Physically Based Shading at Imageworks"), as Blender 4 does.
// - f_dielectric: GGX reflection whose Fresnel is the real one for the ior rescaled by
//   specularIorLevel (F0 times 2 level), remapped to start at specularTint F0 (Blender's
//   "generalized Schlick" with the dielectric curve), over a Lambertian base coupled to it:
//     f_diffuse = baseColor / pi (1 - E_s(mu_o)) (1 - E_s(mu_i)) / (1 - E_s,avg),
//   E_s the specular layer's directional albedo (tabulated for the material's ior). This is
//   reciprocal, and with a white base the albedo is exactly 1: what the specular layer does not
//   reflect, the diffuse base does (the albedo-scaling coupling of Kulla & Conty 2017, section 4).
// - f_glass: the rough dielectric of Walter et al. 2007 (microfacet_interface.h) with the same
//   remapped Fresnel (specular tint at normal incidence, the real ior) and transmission tinted by
//   sqrt(baseColor), so light through a slab (two interfaces) takes on the base colour, as in
//   Blender.
// - The coat: GGX reflection with the coat's dielectric Fresnel, weighted by coatWeight; what it
//   does not reflect passes through, A(mu) = 1 - coatWeight E_coat(mu) each way, absorbed by the
//   coat's tint along the refracted paths, K = mix(1, coatTint^((1/cos_t,o + 1/cos_t,i) / 2),
//   coatWeight) (Blender takes coatTint^(1/cos_t) at the viewing angle alone; this is its
//   reciprocal form, equal where wi mirrors wo).
// - The sheen: sheen_lobe.h's microfibre lobe weighted by sheenWeight and tinted, attenuating what
//   lies below by S(mu) = 1 - sheenWeight max(sheenTint) E_sheen(mu) each way (as Blender's
//   layering takes the largest channel).
// Every attenuation is a product of one factor per direction, so f stays reciprocal; each layer
// passes at most 1 - (its albedo) of the light, so the total never exceeds 1. Light lost inside
// the coat, sheen and glass (single scattering, and what the coat reflects back down) is not
// returned: a white base under a full coat keeps ~92%. Anisotropic lobes get no Kulla-Conty term
// (at grazing angles they reflect more than the isotropic tables say, so it would add light).
//
// Sides: the opaque layers reflect on whichever side they are seen from (both directions are
// mirrored above the surface, as the other opaque materials do); the glass component then knows
// it is inside (ior 1 / eta). Coat and sheen cover both faces: transmitted light passes through
// them on both sides (the same factors, with |cos_i|), which keeps f symmetric and bounded.
//
// Sampling picks a lobe by its estimated share of the albedo at wo (sheen; coat; GGX reflection
// for metal and dielectric specular; cosine for diffuse and multiple scattering; glass), then
// the direction within it; pdf = sum of p_lobe pdf_lobe and eval = sum of the lobes, so light
// sampling and BSDF sampling combine by MIS as usual.
#include <array>
#include <map>
#include <mutex>
#include <stdexcept>
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "fiiray/texture_types.h"
#include "fresnel_f82.h"
#include "microfacet_albedo.h"
#include "microfacet_interface.h"
#include "sheen_lobe.h"

namespace fiiray {
namespace {

constexpr MicrofacetType kGGX = MicrofacetType::GGX;

float f0_from_ior(float eta) {
    float r = (eta - 1) / (eta + 1);
    return r * r;
}
float ior_from_f0(float f0) {
    float s = std::sqrt(std::clamp(f0, 0.0f, 0.999f));
    return (1 + s) / (1 - s);
}
float mean(const Spectrum& s) { return (s.x + s.y + s.z) / 3; }

// A dielectric's reflectance remapped to start at `f0` at normal incidence (Blender's generalized
// Schlick with the real curve): s = (F(c) - F0) / (1 - F0) runs from 0 to 1 like Schlick's
// (1 - c)^5, and F' = f0 + (1 - f0) s. Clamped: beyond an ior of ~3 the unpolarised reflectance
// dips below F0 near Brewster's angle.
struct RemappedFresnel {
    float eta = 1, f0_real = 0;
    explicit RemappedFresnel(float ior) : eta(ior), f0_real(f0_from_ior(ior)) {}
    float s(float cos_i) const {
        if (f0_real >= 1) return 1;
        return std::clamp((fresnel_dielectric(cos_i, eta) - f0_real) / (1 - f0_real), 0.0f, 1.0f);
    }
    Spectrum operator()(float cos_i, const Spectrum& f0) const { return f0 + (Spectrum(1.0f) - f0) * s(cos_i); }
};

// Inputs as the factory reads them; the textured ones are evaluated at every shading point.
struct PrincipledParams {
    SpectrumInput base, specular_tint, coat_tint, sheen_tint;
    FloatInput metallic, roughness, anisotropic, rotation, transmission;
    FloatInput coat_weight, coat_roughness, sheen_weight, sheen_roughness;
    float ior = 1.5f, specular_ior_level = 0.5f, coat_ior = 1.5f;
};

// The albedo tables of specular layers (the dielectric's remapped Fresnel, or the coat's plain
// one) by ior, built once per process and shared by the materials that use them: Blender scenes
// mostly share a few iors, and a table costs ~50 ms to build.
std::shared_ptr<const MicrofacetAlbedoTable> shared_table(bool coat, float eta, const std::function<float(float)>& weight) {
    static std::mutex mutex;
    static std::map<std::pair<bool, float>, std::shared_ptr<const MicrofacetAlbedoTable>> tables;
    std::lock_guard<std::mutex> lock(mutex);
    auto& t = tables[{coat, eta}];
    if (!t) t = std::make_shared<const MicrofacetAlbedoTable>(kGGX, weight);
    return t;
}

enum Lobe { kSheen, kCoat, kSpecular, kCosine, kGlass, kLobes };

class Principled final : public BSDF {
public:
    explicit Principled(PrincipledParams p)
        : p_(std::move(p)), glass_(std::max(p_.ior, 1.001f)) {
        // Blender: F0 of the ior, times 2 specularIorLevel, read back as an ior.
        float f0 = f0_from_ior(p_.ior) * 2 * p_.specular_ior_level;
        dielectric_ = RemappedFresnel(p_.specular_ior_level == 0.5f ? p_.ior : ior_from_f0(f0));
        const RemappedFresnel d = dielectric_;
        if (d.f0_real > 0) specular_albedo_ = shared_table(false, d.eta, [d](float c) { return d.s(c); });
        const float coat_eta = p_.coat_ior;
        if (!(p_.coat_weight.is_constant() && p_.coat_weight.eval({}) == 0) && coat_eta > 1)
            coat_albedo_ = shared_table(true, coat_eta, [coat_eta](float c) { return fresnel_dielectric(c, coat_eta); });
        tangents_ = !(p_.anisotropic.is_constant() && p_.anisotropic.eval({}) == 0);
    }

    Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        if (grazing(wo) || grazing(wi)) return {};
        Point s = at(ctx, wo);
        return eval_work(s, s.to_work(wo), s.to_work(wi), ctx.mode);
    }
    float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const override {
        if (grazing(wo) || grazing(wi)) return 0;
        Point s = at(ctx, wo);
        return pdf_work(s, s.to_work(wo), s.to_work(wi));
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo_in, float uc, Vec2 u) const override {
        if (grazing(wo_in)) return std::nullopt;
        Point s = at(ctx, wo_in);
        Vec3 wo = s.to_work(wo_in);
        int lobe = 0;
        float before = 0;
        while (lobe < kLobes - 1 && uc >= before + s.p[lobe]) before += s.p[lobe++];
        Vec3 wi;
        bool refracted = false;
        switch (lobe) {
            case kSheen: {  // uniform over the hemisphere: the lobe is broad and peaks at grazing angles
                float z = u.x, r = std::sqrt(std::max(0.0f, 1 - z * z)), phi = 2 * kPi * u.y;
                wi = Vec3(r * std::cos(phi), r * std::sin(phi), z);
                break;
            }
            case kCoat: wi = reflect(wo, s.coat.sample_visible(wo, u)); break;
            case kSpecular: wi = reflect(wo, s.mf.sample_visible(wo, u)); break;
            case kCosine: wi = sample_cosine_hemisphere(u); break;
            default: {  // glass: reflect or refract about a visible normal
                Vec3 m = s.mf.sample_visible(wo, u);
                float choice = std::min((uc - before) / s.p[kGlass], 0x1.fffffep-1f);
                if (choice < s.glass_reflect_probability(dot(wo, m))) {
                    wi = reflect(wo, m);
                } else {
                    float etap;
                    std::optional<Vec3> t = refract_about(wo, m, s.glass_eta, etap);
                    if (!t) return std::nullopt;
                    wi = *t;
                    refracted = true;
                }
            }
        }
        // Reflections stay above the surface and refractions go below it, or the pair has another
        // half vector than the one sampled.
        if (!(refracted ? wi.z < 0 : wi.z > 0) || grazing(wi)) return std::nullopt;
        float p = pdf_work(s, wo, wi);
        if (!(p > 0)) return std::nullopt;
        Spectrum f = eval_work(s, wo, wi, ctx.mode);
        float etap = wi.z < 0 ? s.glass_eta : 1;
        return BSDFSample{s.from_work(wi), f / p, p, false, etap};
    }

    bool needs_tangents() const override { return tangents_; }

private:
    // Directions within 1e-4 of the horizon (0.006 degrees) scatter nothing: the albedo tables
    // start there, and below it the coupling would add light the specular layer also reflects.
    static bool grazing(const Vec3& w) { return !(std::fabs(w.z) >= 1e-4f); }

    // The inputs at one shading point and what follows from them at wo.
    struct Point {
        Spectrum base, specular_tint, coat_tint, sheen_tint;
        float metallic = 0, transmission = 0, coat_weight = 0, sheen_weight = 0, sheen_roughness = 0;
        Microfacet mf{kGGX, 1, 1}, coat{kGGX, 1, 1};
        // The roughness the albedo tables are read at: alpha, or for anisotropic surfaces the
        // smaller of the two. An anisotropic lobe can reflect more at grazing angles than any
        // isotropic one of its roughnesses, so Kulla-Conty's compensation, which would then add
        // light, is left out there (the dielectric's coupling errs by well under 1%).
        float alpha = 0, coat_alpha = 0;
        bool isotropic = true;
        float cos_rot = 1, sin_rot = 0;
        bool flip = false;  // wo below the surface: work mirrored, the glass seen from inside
        float glass_eta = 1;
        Spectrum glass_transmit;  // sqrt(baseColor)
        std::array<float, kLobes> p{};

        // The working frame: rotated by anisotropicRotation, mirrored so wo is above.
        Vec3 to_work(const Vec3& w) const {
            return {w.x * cos_rot + w.y * sin_rot, -w.x * sin_rot + w.y * cos_rot, flip ? -w.z : w.z};
        }
        Vec3 from_work(const Vec3& w) const {
            return {w.x * cos_rot - w.y * sin_rot, w.x * sin_rot + w.y * cos_rot, flip ? -w.z : w.z};
        }
        // The glass's choice between reflection and refraction at a facet: by the mean of what
        // each returns.
        float glass_reflect_probability(float cos_om) const;
        RemappedFresnel glass_fresnel{1};
    };

    Point at(const BSDFContext& ctx, const Vec3& wo_in) const;
    // One layer's attenuation of what lies below it, per direction.
    float coat_pass(const Point& s, float mu) const {
        return coat_albedo_ ? 1 - s.coat_weight * coat_albedo_->albedo(s.coat_alpha, mu) : 1;
    }
    float sheen_pass(const Point& s, float mu) const {
        if (s.sheen_weight == 0) return 1;
        return 1 - s.sheen_weight * max_component(s.sheen_tint) * SheenLobe::albedo(s.sheen_roughness, mu);
    }
    // The coat's absorption along the two refracted paths (1 / cos of the refracted angle each).
    Spectrum coat_absorption(const Point& s, float mu_o, float mu_i) const;
    // The dielectric specular layer's albedo per channel: E_s + c (E_1 - E_s), c = tint F0, as
    // the remapped Fresnel is linear in F0.
    Spectrum specular_albedo(const Point& s, float mu, const Spectrum& f0) const {
        if (!specular_albedo_) return {};
        float e1 = microfacet_albedo(kGGX, s.alpha, mu), es = specular_albedo_->albedo(s.alpha, mu);
        return Spectrum(es) + f0 * (e1 - es);
    }
    Spectrum specular_average(const Point& s, const Spectrum& f0) const {
        if (!specular_albedo_) return {};
        float e1 = microfacet_average_albedo(kGGX, s.alpha), es = specular_albedo_->average(s.alpha);
        return Spectrum(es) + f0 * (e1 - es);
    }
    Spectrum dielectric_f0(const Point& s) const { return s.specular_tint * dielectric_.f0_real; }

    Spectrum eval_base(const Point& s, const Vec3& wo, const Vec3& wi, TransportMode mode) const;
    Spectrum eval_work(const Point& s, const Vec3& wo, const Vec3& wi, TransportMode mode) const;
    float pdf_work(const Point& s, const Vec3& wo, const Vec3& wi) const;
    void choose_lobes(Point& s, float mu_o) const;

    PrincipledParams p_;
    RemappedFresnel dielectric_{1}, glass_;
    std::shared_ptr<const MicrofacetAlbedoTable> specular_albedo_, coat_albedo_;
    bool tangents_ = false;
};

float Principled::Point::glass_reflect_probability(float cos_om) const {
    Spectrum f = glass_fresnel(cos_om, specular_tint * glass_fresnel.f0_real);
    float r = mean(f), t = mean((Spectrum(1.0f) - f) * glass_transmit);
    return r + t > 0 ? r / (r + t) : 1;
}

Principled::Point Principled::at(const BSDFContext& ctx, const Vec3& wo_in) const {
    const TextureEvalContext& tex = ctx.tex;
    Point s;
    s.base = p_.base.eval(tex);
    s.specular_tint = p_.specular_tint.eval(tex);
    s.coat_tint = p_.coat_tint.eval(tex);
    s.sheen_tint = p_.sheen_tint.eval(tex);
    s.metallic = std::clamp(p_.metallic.eval(tex), 0.0f, 1.0f);
    s.transmission = std::clamp(p_.transmission.eval(tex), 0.0f, 1.0f);
    s.coat_weight = std::clamp(p_.coat_weight.eval(tex), 0.0f, 1.0f);
    s.sheen_weight = std::clamp(p_.sheen_weight.eval(tex), 0.0f, 1.0f);
    s.sheen_roughness = p_.sheen_roughness.eval(tex);
    // Blender: alpha = roughness^2; anisotropy stretches it along the tangent by
    // 1 / sqrt(1 - 0.9 anisotropic) and shrinks it across by the same factor.
    float r = std::clamp(p_.roughness.eval(tex), 0.0f, 1.0f);
    s.alpha = r * r;
    float aspect = tangents_ ? std::sqrt(1 - 0.9f * std::clamp(p_.anisotropic.eval(tex), 0.0f, 1.0f)) : 1;
    s.mf = Microfacet(kGGX, s.alpha / aspect, s.alpha * aspect);
    s.alpha *= aspect;
    s.isotropic = aspect == 1;
    float rc = std::clamp(p_.coat_roughness.eval(tex), 0.0f, 1.0f);
    s.coat_alpha = rc * rc;
    s.coat = Microfacet(kGGX, s.coat_alpha, s.coat_alpha);
    if (tangents_) {
        float phi = 2 * kPi * p_.rotation.eval(tex);
        s.cos_rot = std::cos(phi);
        s.sin_rot = std::sin(phi);
    }
    s.flip = wo_in.z < 0;
    s.glass_fresnel = RemappedFresnel(s.flip ? 1 / glass_.eta : glass_.eta);  // the same F0 from either side
    s.glass_eta = s.glass_fresnel.eta;
    s.glass_transmit = Spectrum(std::sqrt(s.base.x), std::sqrt(s.base.y), std::sqrt(s.base.z));
    choose_lobes(s, std::fabs(wo_in.z));
    return s;
}

Spectrum Principled::coat_absorption(const Point& s, float mu_o, float mu_i) const {
    if (s.coat_weight == 0 || (s.coat_tint.x == 1 && s.coat_tint.y == 1 && s.coat_tint.z == 1)) return Spectrum(1.0f);
    auto inv_cos_t = [&](float mu) {
        float sin2 = (1 - mu * mu) / (p_.coat_ior * p_.coat_ior);
        return 1 / std::sqrt(std::max(1e-12f, 1 - sin2));
    };
    float depth = 0.5f * (inv_cos_t(mu_o) + inv_cos_t(mu_i));
    Spectrum t(std::pow(s.coat_tint.x, depth), std::pow(s.coat_tint.y, depth), std::pow(s.coat_tint.z, depth));
    return Spectrum(1 - s.coat_weight) + t * s.coat_weight;
}

// Each lobe's estimated share of the albedo at wo; a lobe that may reflect anything keeps a small
// floor, so every direction where f > 0 has pdf > 0.
void Principled::choose_lobes(Point& s, float mu) const {
    std::array<float, kLobes>& w = s.p;
    float sheen = s.sheen_weight * max_component(s.sheen_tint);
    w[kSheen] = sheen > 0 ? sheen * SheenLobe::albedo(s.sheen_roughness, mu) + 1e-3f * sheen : 0;
    float under = 1 - sheen * SheenLobe::albedo(s.sheen_roughness, mu);
    w[kCoat] = coat_albedo_ && s.coat_weight > 0
                   ? under * s.coat_weight * (coat_albedo_->albedo(s.coat_alpha, mu) + 1e-3f)
                   : 0;
    under *= coat_pass(s, mu) * mean(coat_absorption(s, mu, mu));
    float metal = s.metallic, opaque = (1 - s.metallic) * (1 - s.transmission);
    float glass = (1 - s.metallic) * s.transmission;
    float e1 = microfacet_albedo(kGGX, s.alpha, mu);
    float metal_single = 0, metal_multiple = 0;
    if (metal > 0) {
        FresnelF82 fr(s.base, s.specular_tint);
        float f_avg = mean(fr.average());
        metal_single = metal * (0.5f * (mean(fr(mu)) + f_avg) * e1 + 1e-3f);
        metal_multiple = s.isotropic ? metal * (f_avg * (1 - e1) + 1e-3f) : 0;
    }
    float spec = 0, diffuse = 0;
    if (opaque > 0) {
        Spectrum es = specular_albedo(s, mu, dielectric_f0(s));
        spec = specular_albedo_ ? opaque * (mean(es) + 1e-3f) : 0;
        diffuse = opaque * (mean(s.base * (Spectrum(1.0f) - es)) + 1e-3f);
    }
    w[kSpecular] = under * (metal_single + spec);
    w[kCosine] = under * (metal_multiple + diffuse);
    w[kGlass] = under * glass;
    float total = 0;
    for (float v : w) total += v;
    if (!(total > 0)) {
        w = {};
        w[kCosine] = 1;
        return;
    }
    for (float& v : w) v /= total;
}

Spectrum Principled::eval_base(const Point& s, const Vec3& wo, const Vec3& wi, TransportMode mode) const {
    Spectrum f;
    float glass = (1 - s.metallic) * s.transmission;
    if (glass > 0) {
        if (std::optional<InterfacePair> pair = interface_pair(wo, wi, s.glass_eta)) {
            Spectrum fr = s.glass_fresnel(pair->cos_om, s.specular_tint * s.glass_fresnel.f0_real);
            float v = interface_value(s.mf, *pair, wo, wi, mode);
            f += (pair->reflection() ? fr : (Spectrum(1.0f) - fr) * s.glass_transmit) * (glass * v);
        }
    }
    if (!(wi.z > 0)) return f;
    Vec3 m = normalize(wo + wi);
    float cos_om = dot(wo, m);
    if (!(cos_om > 0)) return f;
    float dg = s.mf.D(m) * s.mf.G2(wo, wi) / (4 * wo.z);  // the GGX reflection without Fresnel
    if (s.metallic > 0) {
        FresnelF82 fr(s.base, s.specular_tint);
        Spectrum f_ms = s.isotropic ? kulla_conty_lobe(kGGX, s.alpha, wo.z, wi.z, fr.average()) : Spectrum();
        f += (fr(cos_om) * dg + f_ms) * s.metallic;
    }
    float opaque = (1 - s.metallic) * (1 - s.transmission);
    if (opaque > 0) {
        Spectrum f0 = dielectric_f0(s);
        if (specular_albedo_) f += dielectric_(cos_om, f0) * (opaque * dg);
        Spectrum e_o = specular_albedo(s, wo.z, f0), e_i = specular_albedo(s, wi.z, f0);
        Spectrum e_avg = specular_average(s, f0);
        for (int c = 0; c < 3; ++c) {
            float rest = 1 - e_avg[c];
            if (rest > 1e-6f)
                f[c] += opaque * s.base[c] * kInvPi * wi.z * std::max(0.0f, 1 - e_o[c]) * std::max(0.0f, 1 - e_i[c]) / rest;
        }
    }
    return f;
}

Spectrum Principled::eval_work(const Point& s, const Vec3& wo, const Vec3& wi, TransportMode mode) const {
    if (!(wo.z > 0) || wi.z == 0) return {};
    float mu_o = wo.z, mu_i = std::fabs(wi.z);
    Spectrum f = eval_base(s, wo, wi, mode) * (coat_pass(s, mu_o) * coat_pass(s, mu_i)) *
                 coat_absorption(s, mu_o, mu_i);
    if (wi.z > 0 && coat_albedo_ && s.coat_weight > 0) {
        Vec3 m = normalize(wo + wi);
        float c = dot(wo, m);
        if (c > 0)
            f += Spectrum(s.coat_weight * fresnel_dielectric(c, p_.coat_ior) * s.coat.D(m) * s.coat.G2(wo, wi) /
                          (4 * wo.z));
    }
    f *= sheen_pass(s, mu_o) * sheen_pass(s, mu_i);
    if (wi.z > 0 && s.sheen_weight > 0)
        f += s.sheen_tint * (s.sheen_weight * SheenLobe::value(s.sheen_roughness, wo, wi));
    return f;
}

float Principled::pdf_work(const Point& s, const Vec3& wo, const Vec3& wi) const {
    if (!(wo.z > 0) || wi.z == 0) return 0;
    float p = 0;
    if (s.p[kGlass] > 0) {
        if (std::optional<InterfacePair> pair = interface_pair(wo, wi, s.glass_eta)) {
            float pr = s.glass_reflect_probability(pair->cos_om);
            p += s.p[kGlass] * (pair->reflection() ? pr : 1 - pr) * s.mf.visible_pdf(wo, pair->m) * pair->jacobian;
        }
    }
    if (!(wi.z > 0)) return p;
    p += s.p[kSheen] / (2 * kPi) + s.p[kCosine] * cosine_hemisphere_pdf(wi.z);
    Vec3 m = normalize(wo + wi);
    float cos_om = dot(wo, m);
    if (cos_om > 0) {
        if (s.p[kSpecular] > 0) p += s.p[kSpecular] * s.mf.visible_pdf(wo, m) / (4 * cos_om);
        if (s.p[kCoat] > 0) p += s.p[kCoat] * s.coat.visible_pdf(wo, m) / (4 * cos_om);
    }
    return p;
}

}  // namespace

const MaterialType& principled_material() {
    auto factor = [](std::string name, double fallback, std::string doc) {
        return number_param(std::move(name), fallback, 0.0, 1.0, std::move(doc)).textured();
    };
    auto colour = [](std::string name, float fallback, std::string doc) {
        return reflectance_param(std::move(name), fallback, std::move(doc)).textured();
    };
    static const ParamSpec base = colour("baseColor", 0.8f, "colour of the diffuse base, the metal's F0 and the glass's tint");
    static const ParamSpec metallic = factor("metallic", 0.0, "0: dielectric, 1: metal (F82-tint Fresnel), between: a mix");
    static const ParamSpec roughness = factor("roughness", 0.5, "microfacet roughness of specular reflection and transmission (GGX alpha = roughness^2)");
    static const ParamSpec ior = number_param("ior", 1.5, 1.0, 10.0, "index of refraction of the dielectric and the glass (constant: the energy tables are built for it)");
    static const ParamSpec level = number_param("specularIorLevel", 0.5, 0.0, 1.0, "scales the dielectric's F0 by 2x this (0.5: as the ior says, 0: no reflection); constant");
    static const ParamSpec spec_tint = colour("specularTint", 1.0f, "dielectric: tint of F0 at normal incidence; metal: the edge colour at 82 degrees");
    static const ParamSpec aniso = factor("anisotropic", 0.0, "stretches the roughness along the tangent (dp/du): aspect sqrt(1 - 0.9 anisotropic)");
    static const ParamSpec rotation = factor("anisotropicRotation", 0.0, "turns the anisotropy's tangent about the normal, 1 = a full turn");
    static const ParamSpec transmission = factor("transmissionWeight", 0.0, "share of the dielectric that is glass (rough refraction) instead of diffuse");
    static const ParamSpec coat = factor("coatWeight", 0.0, "weight of the clear coat layer on top");
    static const ParamSpec coat_roughness = factor("coatRoughness", 0.03, "roughness of the coat (alpha = coatRoughness^2)");
    static const ParamSpec coat_ior = number_param("coatIor", 1.5, 1.0, 4.0, "index of refraction of the coat; constant");
    static const ParamSpec coat_tint = colour("coatTint", 1.0f, "colour the coat absorbs toward, reached at normal incidence");
    static const ParamSpec sheen = factor("sheenWeight", 0.0, "weight of the sheen (microfibre) layer on top of everything");
    static const ParamSpec sheen_roughness = factor("sheenRoughness", 0.5, "roughness of the sheen's fibres (clamped to >= 0.05)");
    static const ParamSpec sheen_tint = colour("sheenTint", 1.0f, "colour of the sheen");
    static const ParamSpec emission_colour =
        colour_param("emissionColor", 1.0f, 0.0f, 1e6f, "colour of the emitted light (an emissive map)").textured();
    static const ParamSpec emission_strength = number_param("emissionStrength", 0.0, 0.0, 1e6, "radiance of the emission = emissionColor x this; 0: none");
    static const ParamSpec alpha = factor("alpha", 1.0, "opacity: below 1 rays pass the surface with probability 1 - alpha, as with `mask`");
    static const MaterialType type{
        {"material", "principled",
         "Blender 4's Principled BSDF: metal, dielectric and glass under a coat and a sheen (see \"The principled material\")",
         {base, metallic, roughness, ior, level, spec_tint, aniso, rotation, transmission, coat, coat_roughness, coat_ior,
          coat_tint, sheen, sheen_roughness, sheen_tint, emission_colour, emission_strength, alpha}},
        [](const ParamMap& p, const std::vector<Material>&) {
            PrincipledParams in;
            in.base = p.colour_input(base);
            in.metallic = p.number_input(metallic);
            in.roughness = p.number_input(roughness);
            in.ior = static_cast<float>(p.number(ior));
            in.specular_ior_level = static_cast<float>(p.number(level));
            in.specular_tint = p.colour_input(spec_tint);
            in.anisotropic = p.number_input(aniso);
            in.rotation = p.number_input(rotation);
            in.transmission = p.number_input(transmission);
            in.coat_weight = p.number_input(coat);
            in.coat_roughness = p.number_input(coat_roughness);
            in.coat_ior = static_cast<float>(p.number(coat_ior));
            in.coat_tint = p.colour_input(coat_tint);
            in.sheen_weight = p.number_input(sheen);
            in.sheen_roughness = p.number_input(sheen_roughness);
            in.sheen_tint = p.colour_input(sheen_tint);
            Material m = reflector(std::make_shared<Principled>(std::move(in)));
            // Emission is what area lights read (Blender's is under the coat; here it is not).
            SpectrumInput emitted = p.colour_input(emission_colour);
            Spectrum strength(static_cast<float>(p.number(emission_strength)));
            m.emission = emitted.is_constant() ? SpectrumInput(emitted.max_value() * strength)
                                               : SpectrumInput(scaled_texture(std::move(emitted), strength));
            m.two_sided = true;  // Blender's emissive meshes glow on both sides
            FloatInput opacity = p.number_input(alpha);
            if (!(opacity.is_constant() && opacity.eval({}) == 1)) {
                if (m.is_emitter())
                    throw std::invalid_argument("parameters 'alpha' and 'emissionStrength' cannot be combined: a "
                                                "cut-out emitter is not supported yet");
                m.opacity = opacity;
                m.masked = true;
            }
            return m;
        }};
    return type;
}

}  // namespace fiiray
