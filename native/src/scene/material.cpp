#include "fiiray/material.h"
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"

namespace fiiray {

ParamSpec reflectance_param(std::string name, float fallback, std::string doc) {
    return colour_param(std::move(name), fallback, 0.0f, 1.0f, std::move(doc));
}

ParamSpec ior_param(std::string doc) { return number_param("ior", 1.5, 1.0, 10.0, std::move(doc)); }

BSDFPtr nested_bsdf(const ParamMap& p, const ParamSpec& spec, const std::vector<Material>& earlier) {
    const Material& m = earlier[p.material_index(spec, earlier.size())];
    if (m.is_emitter())
        throw std::invalid_argument("parameter '" + spec.name + "' may not be an emitter (a light inside another "
                                    "material would not be found by light sampling)");
    if (m.masked)
        throw std::invalid_argument("parameter '" + spec.name + "' may not be a mask: a mask must be the "
                                    "material objects use (put the other material inside the mask)");
    return m.bsdf;
}

const MaterialType& emitter_material() {
    static const ParamSpec radiance = colour_param("radiance", 1.0f, 0.0f, 1e12f, "emitted radiance").textured();
    static const ParamSpec two_sided = bool_param("twoSided", false, "emit from the back side too");
    // An emitter may also reflect (e.g. the walls of a glowing furnace); by default it is black.
    static const ParamSpec color = reflectance_param("color", 0.0f, "diffuse reflectance under the emission");
    static const MaterialType type{
        {"material", "emitter",
         "makes a mesh an area light emitting `radiance` from its front (both sides if `twoSided`)",
         {radiance, two_sided, color}},
        [](const ParamMap& p, const std::vector<Material>&) {
            Material m;
            m.emission = p.colour_input(radiance);
            m.two_sided = p.flag(two_sided);
            Spectrum base = p.colour(color);
            m.bsdf = is_black(base) ? make_black() : make_lambert(base);
            return m;
        }};
    return type;
}

const std::vector<const MaterialType*>& material_types() {
    static const std::vector<const MaterialType*> types = {
        &diffuse_material(), &oren_nayar_material(), &perfect_specular_material(),
        &glass_material(),   &specular_material(),   &phong_material(),
        &conductor_material(), &rough_conductor_material(), &rough_dielectric_material(),
        &thin_dielectric_material(), &plastic_material(), &rough_plastic_material(), &principled_material(),
        &emitter_material(), &mix_material(),        &fresnel_mix_material(),
        &normal_map_material(), &bump_map_material(), &mask_material()};
    return types;
}

Material make_material(const std::string& type, const ParamMap& params, const std::vector<Material>& earlier) {
    const MaterialType& t = find_type(material_types(), "material", type);
    params.reject_unknown(t.schema);
    Material m = t.make(params, earlier);
    m.type = type;
    m.tangents = m.bsdf->needs_tangents();
    return m;
}

}  // namespace fiiray
