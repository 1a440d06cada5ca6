// Projections follow the object's own axes (z up): spherical maps longitude to s (0.5 at +x,
// increasing toward +y) and latitude to t (0 at -z, 1 at +z); cylindrical maps longitude to s and
// z to t; planar maps x, y to s, t. Their footprints are converted from world units with the
// projection's local scale (unit radius for the angular ones).
#include "fiiray/texture_mapping.h"
#include <algorithm>
#include <cmath>

namespace fiiray {
namespace {

const ParamSpec& mapping_param() {
    static const ParamSpec p = enum_param("mapping", "uv", {"uv", "spherical", "cylindrical", "planar"},
                                          "where coordinates come from: the mesh's uvs or a projection of the "
                                          "object-space position");
    return p;
}
const ParamSpec& scale_u() {
    static const ParamSpec p = number_param("scaleU", 1.0, -1e6, 1e6, "repeats of the texture along u");
    return p;
}
const ParamSpec& scale_v() {
    static const ParamSpec p = number_param("scaleV", 1.0, -1e6, 1e6, "repeats of the texture along v");
    return p;
}
const ParamSpec& rotation() {
    static const ParamSpec p = number_param("rotation", 0.0, -3600, 3600, "rotation of the texture, degrees counter-clockwise");
    return p;
}
const ParamSpec& offset_u() {
    static const ParamSpec p = number_param("offsetU", 0.0, -1e6, 1e6, "shift along u, after scale and rotation");
    return p;
}
const ParamSpec& offset_v() {
    static const ParamSpec p = number_param("offsetV", 0.0, -1e6, 1e6, "shift along v, after scale and rotation");
    return p;
}

}  // namespace

std::vector<ParamSpec> TextureMapping::params() {
    return {mapping_param(), scale_u(), scale_v(), rotation(), offset_u(), offset_v()};
}

TextureMapping::TextureMapping(const ParamMap& p) {
    const std::string kind = p.choice(mapping_param());
    kind_ = kind == "spherical" ? Kind::Spherical : kind == "cylindrical" ? Kind::Cylindrical
          : kind == "planar"    ? Kind::Planar    : Kind::UV;
    float su = static_cast<float>(p.number(scale_u())), sv = static_cast<float>(p.number(scale_v()));
    float a = static_cast<float>(p.number(rotation()) * kPi / 180.0);
    float c = std::cos(a), s = std::sin(a);
    m_[0][0] = c * su, m_[0][1] = -s * sv;
    m_[1][0] = s * su, m_[1][1] = c * sv;
    offset_ = {static_cast<float>(p.number(offset_u())), static_cast<float>(p.number(offset_v()))};
    width_scale_ = std::max(std::fabs(su), std::fabs(sv));
}

TextureCoordinates TextureMapping::map(const TextureEvalContext& ctx) const {
    Vec2 st = ctx.uv;
    float width = ctx.uv_width;
    const Vec3& p = ctx.p;
    switch (kind_) {
        case Kind::UV: break;
        case Kind::Spherical: {
            float r = length(p);
            float z = r > 0 ? std::clamp(p.z / r, -1.0f, 1.0f) : 0.0f;
            st = {0.5f + std::atan2(p.y, p.x) * (0.5f * kInvPi), 0.5f + std::asin(z) * kInvPi};
            width = r > 0 ? ctx.width / (2 * kPi * r) : 0;
            break;
        }
        case Kind::Cylindrical: {
            float r = std::sqrt(p.x * p.x + p.y * p.y);
            st = {0.5f + std::atan2(p.y, p.x) * (0.5f * kInvPi), p.z};
            width = r > 0 ? ctx.width / (2 * kPi * r) : 0;
            break;
        }
        case Kind::Planar:
            st = {p.x, p.y};
            width = ctx.width;
            break;
    }
    Vec2 out{m_[0][0] * st.x + m_[0][1] * st.y + offset_.x, m_[1][0] * st.x + m_[1][1] * st.y + offset_.y};
    return {out, width * width_scale_};
}

}  // namespace fiiray
