// Alpha masks (cut-outs): a material that is there only where its opacity says. Rays of every
// kind (camera, shadow, indirect) pass the surface with probability 1 - opacity, decided in
// traversal (Scene::opaque_at), so a leaf's cut-away parts neither show, shade nor cast shadows.
// A masked emitter emits only where it is there (light_area.cpp).
#include <stdexcept>
#include "fiiray/material_types.h"

namespace fiiray {

const MaterialType& mask_material() {
    static const ParamSpec material = material_reference_param("material", "the material where the surface is there");
    static const ParamSpec opacity =
        number_param("opacity", 1.0, 0.0, 1.0, "1: the surface is there; 0: cut away (an image's `a` channel)")
            .textured();
    static const MaterialType type{
        {"material", "mask", "a material with cut-away parts: rays pass where opacity is below 1",
         {material, opacity}},
        [](const ParamMap& p, const std::vector<Material>& earlier) {
            Material m = earlier[p.material_index(material, earlier.size())];
            if (m.masked)
                throw std::invalid_argument("parameter 'material' is already a mask; mask the material inside it");
            m.opacity = p.number_input(opacity);
            m.masked = true;
            return m;
        }};
    return type;
}

}  // namespace fiiray
