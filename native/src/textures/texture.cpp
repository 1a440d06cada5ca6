#include "fiiray/texture.h"

namespace fiiray {

Vec2 Texture::eval_float_gradient(const TextureEvalContext& ctx) const {
    // A step small against any feature a bump map is made of, large against float rounding.
    constexpr float h = 1e-3f;
    TextureEvalContext c = ctx;
    c.width = c.uv_width = 0;
    auto at = [&](float du, float dv) {
        c.uv = {ctx.uv.x + du, ctx.uv.y + dv};
        return eval_float(c);
    };
    return {(at(h, 0) - at(-h, 0)) / (2 * h), (at(0, h) - at(0, -h)) / (2 * h)};
}

}  // namespace fiiray
