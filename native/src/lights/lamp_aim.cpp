// Where a lamp that points somewhere (spot, projector) points, and which way its image is up.
#include <cmath>
#include <stdexcept>
#include "fiiray/light_types.h"

namespace fiiray {

const ParamSpec& aim_direction_param() {
    static const ParamSpec p = optional_vector_param("direction", "the lamp's axis", "toward target, else straight down (0 0 -1)");
    return p;
}
const ParamSpec& aim_target_param() {
    static const ParamSpec p = optional_vector_param("target", "a point the axis passes through", "unset: direction decides");
    return p;
}
const ParamSpec& aim_up_param() {
    static const ParamSpec p =
        optional_vector_param("up", "the projected image's up, seen from the lamp", "+z, or +y for a vertical axis");
    return p;
}

Frame lamp_aim(const ParamMap& p, const Vec3& position, const std::string& lamp) {
    Vec3 axis(0, 0, -1);
    if (p.has("target")) {
        if (p.has("direction")) throw std::invalid_argument(lamp + ": give 'direction' or 'target', not both");
        axis = p.vector(aim_target_param()) - position;
    } else if (p.has("direction")) {
        axis = p.vector(aim_direction_param());
    }
    if (!(length(axis) > 0)) throw std::invalid_argument(lamp + ": its direction is zero (or its target is its position)");
    Vec3 n = normalize(axis);
    Vec3 up = p.has("up") ? p.vector(aim_up_param()) : std::fabs(n.z) < 0.999f ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
    up = up - n * dot(up, n);
    if (!(length(up) > 1e-6f)) throw std::invalid_argument(lamp + ": 'up' must not be parallel to the axis");
    up = normalize(up);
    return Frame(cross(n, up), up, n);
}

}  // namespace fiiray
