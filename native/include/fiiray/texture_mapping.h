// How a texture finds its 2D coordinates at a surface point: the mesh's uvs or a projection of
// the object-space position, then a 2D transform (scale, then rotation, then offset).
#pragma once
#include <vector>
#include "fiiray/param_schema.h"
#include "fiiray/params.h"
#include "fiiray/texture.h"

namespace fiiray {

struct TextureCoordinates {
    Vec2 st;
    float width;  // of the footprint, in st units
};

class TextureMapping {
public:
    enum class Kind { UV, Spherical, Cylindrical, Planar };
    explicit TextureMapping(const ParamMap& params);
    TextureCoordinates map(const TextureEvalContext& ctx) const;
    bool is_uv() const { return kind_ == Kind::UV; }
    // A gradient over (s, t) carried back to (u, v), for the uv mapping (the transform's transpose).
    Vec2 to_uv_gradient(Vec2 d_st) const {
        return {m_[0][0] * d_st.x + m_[1][0] * d_st.y, m_[0][1] * d_st.x + m_[1][1] * d_st.y};
    }

    // The parameters every texture type that maps coordinates declares after its own.
    static std::vector<ParamSpec> params();

private:
    Kind kind_ = Kind::UV;
    float m_[2][2] = {{1, 0}, {0, 1}};  // rotation times scale
    Vec2 offset_;
    float width_scale_ = 1;  // how much the transform stretches footprints (its larger factor)
};

}  // namespace fiiray
