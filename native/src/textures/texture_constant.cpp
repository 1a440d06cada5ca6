// One colour everywhere: a texture node where a texture is expected (a scale's factor).
#include "fiiray/texture_types.h"

namespace fiiray {
namespace {

class ConstantTexture final : public Texture {
public:
    explicit ConstantTexture(const Spectrum& value) : value_(value) {}
    Spectrum eval(const TextureEvalContext&) const override { return value_; }
    Spectrum min_value() const override { return value_; }
    Spectrum max_value() const override { return value_; }

private:
    Spectrum value_;
};

}  // namespace

const TextureType& constant_texture() {
    static const ParamSpec color = colour_param("color", 1.0f, -1e9f, 1e9f, "the value");
    static const TextureType type{{"texture", "constant", "one colour everywhere", {color}},
                                  [](const ParamMap& p, ImageData*) -> TexturePtr {
                                      return std::make_shared<ConstantTexture>(p.colour(color));
                                  }};
    return type;
}

}  // namespace fiiray
