// An image texture: texels through a MIP map, filtered trilinearly by the ray cone's footprint
// (Akenine-Möller et al. 2021, "Improved Shader and Texture Level of Detail Using Ray Cones"),
// bilinearly at the finest level, or by nearest texel (for data that must not be blended).
#include <algorithm>
#include "fiiray/texture_mapping.h"
#include "fiiray/texture_types.h"

namespace fiiray {
namespace {

enum class Filter { Nearest, Bilinear, Trilinear };
enum class Channel { RGB, R, G, B, A };

class ImageTexture final : public Texture {
public:
    ImageTexture(MipMap mip, Filter filter, Channel channel, TextureMapping mapping)
        : mip_(std::move(mip)), filter_(filter), channel_(channel), mapping_(mapping) {}

    Spectrum eval(const TextureEvalContext& ctx) const override { return pick(lookup(ctx)); }

    float eval_float(const TextureEvalContext& ctx) const override {
        if (channel_ == Channel::RGB && mip_.channels() >= 3) return luminance(pick(lookup(ctx)));
        return pick(lookup(ctx)).x;
    }

    // Exact for the bilinear image (Mitsuba's bitmap does the same), whatever the filter.
    Vec2 eval_float_gradient(const TextureEvalContext& ctx) const override {
        if (!mapping_.is_uv()) return Texture::eval_float_gradient(ctx);
        const int n = mip_.channels();
        if (channel_ == Channel::A && n != 2 && n != 4) return {};  // opaque everywhere
        TexelValue ds, dt;
        mip_.bilinear_gradient(mapping_.map(ctx).st, ds, dt);
        auto value = [&](const TexelValue& v) {
            Spectrum c = pick(v);
            return channel_ == Channel::RGB && mip_.channels() >= 3 ? luminance(c) : c.x;
        };
        return mapping_.to_uv_gradient({value(ds), value(dt)});
    }

    Spectrum min_value() const override { return pick(mip_.min_value()); }
    Spectrum max_value() const override { return pick(mip_.max_value()); }
    size_t memory_bytes() const override { return sizeof(*this) + mip_.memory_bytes(); }

private:
    TexelValue lookup(const TextureEvalContext& ctx) const {
        TextureCoordinates tc = mapping_.map(ctx);
        switch (filter_) {
            case Filter::Nearest: return mip_.nearest(tc.st);
            case Filter::Bilinear: return mip_.bilinear(0, tc.st);
            case Filter::Trilinear: return mip_.trilinear(tc.st, tc.width);
        }
        return {};
    }

    // The channels asked for, as a colour: grey images and single channels are replicated;
    // images without alpha are opaque.
    Spectrum pick(const TexelValue& v) const {
        const int n = mip_.channels();
        switch (channel_) {
            case Channel::RGB: return n >= 3 ? Spectrum(v.c[0], v.c[1], v.c[2]) : Spectrum(v.c[0]);
            case Channel::R: return Spectrum(v.c[0]);
            case Channel::G: return Spectrum(n >= 3 ? v.c[1] : v.c[0]);
            case Channel::B: return Spectrum(n >= 3 ? v.c[2] : v.c[0]);
            case Channel::A: return Spectrum(n == 2 || n == 4 ? v.c[n - 1] : 1.0f);
        }
        return {};
    }

    MipMap mip_;
    Filter filter_;
    Channel channel_;
    TextureMapping mapping_;
};

}  // namespace

const TextureType& image_texture() {
    static const ParamSpec filter =
        enum_param("filter", "trilinear", {"trilinear", "bilinear", "nearest"},
                   "trilinear: MIP levels chosen by the ray's footprint; bilinear or nearest: the full-size image only");
    static const ParamSpec wrap =
        enum_param("wrap", "repeat", {"repeat", "clamp", "mirror"}, "what lies outside the image's [0, 1] square");
    static const ParamSpec channel = enum_param("channel", "rgb", {"rgb", "r", "g", "b", "a"},
                                                "the channels used: colour, or one channel (alpha: `a`) as grey");
    static const TextureType type{
        {"texture", "image", "an image file's texels", [] {
             std::vector<ParamSpec> params = {filter, wrap, channel};
             for (const ParamSpec& p : TextureMapping::params()) params.push_back(p);
             return params;
         }()},
        [](const ParamMap& p, ImageData* image) -> TexturePtr {
            const std::string f = p.choice(filter), w = p.choice(wrap), c = p.choice(channel);
            WrapMode mode = w == "clamp" ? WrapMode::Clamp : w == "mirror" ? WrapMode::Mirror : WrapMode::Repeat;
            Filter fm = f == "nearest" ? Filter::Nearest : f == "bilinear" ? Filter::Bilinear : Filter::Trilinear;
            Channel ch = c == "r" ? Channel::R : c == "g" ? Channel::G : c == "b" ? Channel::B
                       : c == "a" ? Channel::A : Channel::RGB;
            TextureMapping mapping(p);
            return std::make_shared<ImageTexture>(MipMap(*image, mode), fm, ch, mapping);
        }};
    return type;
}

}  // namespace fiiray
