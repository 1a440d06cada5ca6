// The product of two inputs, each a colour or a texture: brightens or tints a texture.
#include <algorithm>
#include "fiiray/texture_types.h"

namespace fiiray {
namespace {

class ScaleTexture final : public Texture {
public:
    ScaleTexture(SpectrumInput a, SpectrumInput b, Spectrum lo, Spectrum hi)
        : a_(std::move(a)), b_(std::move(b)), lo_(lo), hi_(hi) {}
    Spectrum eval(const TextureEvalContext& ctx) const override { return a_.eval(ctx) * b_.eval(ctx); }
    Spectrum min_value() const override { return lo_; }
    Spectrum max_value() const override { return hi_; }

private:
    SpectrumInput a_, b_;
    Spectrum lo_, hi_;
};

}  // namespace

TexturePtr scaled_texture(SpectrumInput a, SpectrumInput b) {
    // The product's bounds per channel are among the products of the factors' bounds.
    Spectrum alo = a.min_value(), ahi = a.max_value(), blo = b.min_value(), bhi = b.max_value();
    Spectrum lo, hi;
    for (int i = 0; i < 3; ++i) {
        float c[4] = {alo[i] * blo[i], alo[i] * bhi[i], ahi[i] * blo[i], ahi[i] * bhi[i]};
        lo[i] = *std::min_element(c, c + 4);
        hi[i] = *std::max_element(c, c + 4);
    }
    return std::make_shared<ScaleTexture>(std::move(a), std::move(b), lo, hi);
}

const TextureType& scale_texture() {
    static const ParamSpec texture = colour_param("texture", 1.0f, -1e9f, 1e9f, "the input scaled").textured();
    static const ParamSpec scale = colour_param("scale", 1.0f, -1e9f, 1e9f, "the factor").textured();
    static const TextureType type{
        {"texture", "scale", "a texture multiplied by a factor", {texture, scale}},
        [](const ParamMap& p, ImageData*) -> TexturePtr {
            return scaled_texture(p.colour_input(texture), p.colour_input(scale));
        }};
    return type;
}

}  // namespace fiiray
