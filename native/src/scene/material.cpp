#include "fiiray/material.h"
#include <stdexcept>
#include "fiiray/bsdfs.h"

namespace fiiray {
namespace {

constexpr double kMaxIor = 10.0;

BSDFPtr component(const ParamMap& p, const std::string& name, const std::vector<Material>& earlier) {
    double index = p.number(name, -1, -1, 1e9);
    if (index < 0 || index >= static_cast<double>(earlier.size()) || index != static_cast<int64_t>(index))
        throw std::invalid_argument("mixture parameter '" + name + "' must name an earlier material");
    const Material& m = earlier[static_cast<size_t>(index)];
    if (m.is_emitter()) throw std::invalid_argument("mixture parameter '" + name + "' may not be an emitter");
    return m.bsdf;
}

}  // namespace

Material make_material(const std::string& type, const ParamMap& p, const std::vector<Material>& earlier) {
    Material m;
    m.type = type;
    // Reflectances above 1 would create energy; they are rejected, not clamped.
    auto reflectance = [&](const char* name, float fallback) { return p.color(name, Vec3(fallback), 0.0f, 1.0f); };
    auto ior = [&](double fallback) { return static_cast<float>(p.number("ior", fallback, 1.0, kMaxIor)); };
    if (type == "diffuse") {
        m.bsdf = make_lambert(reflectance("color", 0.8f));
    } else if (type == "orenNayar") {
        m.bsdf = make_oren_nayar(reflectance("color", 0.8f), static_cast<float>(p.number("sigma", 0.3, 0.0, 10.0)));
    } else if (type == "perfectSpecular") {
        m.bsdf = make_mirror(reflectance("color", 1.0f));
    } else if (type == "glass") {
        m.bsdf = make_dielectric(reflectance("color", 1.0f), ior(1.5));
    } else if (type == "specular") {
        m.bsdf = make_fresnel_coat(reflectance("color", 0.8f), reflectance("specularColor", 1.0f), ior(1.5));
    } else if (type == "phong") {
        m.bsdf = make_blinn_phong(reflectance("color", 0.5f), reflectance("specularColor", 0.5f),
                                  static_cast<float>(p.number("exponent", 50.0, 0.0, 1e7)), ior(1.5),
                                  p.flag("specularReflection", false));
    } else if (type == "emitter") {
        m.emission = p.color("radiance", Vec3(1.0f), 0.0f, 1e12f);
        m.two_sided = p.flag("twoSided", false);
        // An emitter may also reflect (e.g. the walls of a glowing furnace); by default it is black.
        Spectrum base = reflectance("color", 0.0f);
        m.bsdf = is_black(base) ? make_black() : make_lambert(base);
    } else if (type == "mix") {
        m.bsdf = make_mix(component(p, "a", earlier), component(p, "b", earlier),
                          static_cast<float>(p.number("ratio", 0.5, 0.0, 1.0)));
    } else if (type == "fresnelMix") {
        m.bsdf = make_fresnel_mix(component(p, "a", earlier), component(p, "b", earlier), ior(1.5));
    } else {
        throw std::invalid_argument("unknown material type '" + type +
                                    "'; use one of: diffuse, orenNayar, perfectSpecular, glass, specular, phong, "
                                    "emitter, mix, fresnelMix");
    }
    p.reject_unknown();
    return m;
}

}  // namespace fiiray
