// Textures: colours and numbers that vary over a surface, and the inputs materials read their
// parameters through. An input holds a constant or a texture; a constant costs one branch and
// no lookup, so untextured scenes pay nothing for textures existing.
#pragma once
#include <memory>
#include "fiiray/vec.h"

namespace fiiray {

// Where a texture is looked up.
struct TextureEvalContext {
    Vec2 uv;
    // Width of the lookup's footprint (from the ray cone) in world units and in uv units; 0 asks
    // for the finest detail.
    float width = 0, uv_width = 0;
    Vec3 p;  // object-space position, for the projected mappings (spherical, cylindrical, planar)
    Spectrum vertex_color{1.0f};  // the mesh's interpolated vertex colour; white without one
};

class Texture {
public:
    virtual ~Texture() = default;
    virtual Spectrum eval(const TextureEvalContext& ctx) const = 0;
    // The texture as a number (roughness, a mix ratio): colour textures give their luminance.
    virtual float eval_float(const TextureEvalContext& ctx) const { return luminance(eval(ctx)); }
    // d eval_float / d(u, v) at the finest detail, for bump maps. By central differences unless
    // a texture knows better.
    virtual Vec2 eval_float_gradient(const TextureEvalContext& ctx) const;
    // Per channel, bounds of every value a lookup can return (filtering never leaves them), so
    // a reflectance texture is checked against its parameter's range once, at load.
    virtual Spectrum min_value() const = 0;
    virtual Spectrum max_value() const = 0;
    virtual size_t memory_bytes() const { return 0; }
};

using TexturePtr = std::shared_ptr<const Texture>;

// A material's colour parameter.
class SpectrumInput {
public:
    SpectrumInput(const Spectrum& value = {}) : value_(value) {}  // NOLINT: constants convert
    explicit SpectrumInput(TexturePtr texture) : texture_(std::move(texture)) {}
    Spectrum eval(const TextureEvalContext& ctx) const { return texture_ ? texture_->eval(ctx) : value_; }
    bool is_constant() const { return !texture_; }
    Spectrum min_value() const { return texture_ ? texture_->min_value() : value_; }
    Spectrum max_value() const { return texture_ ? texture_->max_value() : value_; }

private:
    Spectrum value_;
    TexturePtr texture_;
};

// A material's number parameter.
class FloatInput {
public:
    FloatInput(float value = 0) : value_(value) {}  // NOLINT: constants convert
    explicit FloatInput(TexturePtr texture) : texture_(std::move(texture)) {}
    float eval(const TextureEvalContext& ctx) const { return texture_ ? texture_->eval_float(ctx) : value_; }
    Vec2 gradient(const TextureEvalContext& ctx) const { return texture_ ? texture_->eval_float_gradient(ctx) : Vec2(); }
    bool is_constant() const { return !texture_; }

private:
    float value_;
    TexturePtr texture_;
};

}  // namespace fiiray
