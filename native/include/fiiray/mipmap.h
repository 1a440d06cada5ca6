// An image texture's texels and their MIP pyramid, built once at load. 8-bit images stay 8-bit
// (sRGB-encoded ones are decoded by table at lookup), so a texel costs its channels' bytes and
// the pyramid a third more; floating-point images are kept as float.
#pragma once
#include <cstdint>
#include <vector>
#include "fiiray/vec.h"

namespace fiiray {

enum class TexelEncoding { Srgb8, Linear8, Float32 };
enum class WrapMode { Repeat, Clamp, Mirror };

// Pixels as the loader read them (a view: the MIP map copies them once, into its own storage):
// row 0 is the image's top row; `bytes` or `floats` holds width * height * channels values by
// the encoding. In sRGB images only the colour channels (the first, or the first three of three
// or four) are encoded; alpha is linear.
struct ImageData {
    int width = 0, height = 0, channels = 0;
    TexelEncoding encoding = TexelEncoding::Float32;
    const uint8_t* bytes = nullptr;
    const float* floats = nullptr;
};

// Linear channel values of one lookup.
struct TexelValue {
    float c[4] = {0, 0, 0, 0};
};

class MipMap {
public:
    // Builds the levels on `threads` threads (0: every core).
    MipMap(const ImageData& image, WrapMode wrap, int threads = 0);

    int channels() const { return channels_; }
    int levels() const { return static_cast<int>(levels_.size()); }
    int width(int level = 0) const { return levels_[size_t(level)].width; }
    int height(int level = 0) const { return levels_[size_t(level)].height; }
    // (s, t) in [0,1]^2 spans the image with (0, 0) at its bottom-left corner (Blender's and
    // Mitsuba's uv orientation); outside it the wrap mode applies.
    TexelValue nearest(Vec2 st) const;
    TexelValue bilinear(int level, Vec2 st) const;
    // d bilinear(0, st) / d(s, t), per channel.
    void bilinear_gradient(Vec2 st, TexelValue& d_ds, TexelValue& d_dt) const;
    // Between the two levels whose texels are nearest the footprint's width (in st units).
    TexelValue trilinear(Vec2 st, float width) const;
    // The continuous level whose texels are `width` wide, clamped to the pyramid.
    float level_for(float width) const;
    TexelValue texel(int level, int x, int y) const;  // wrapped coordinates
    // Per channel, the smallest and largest value in the image (no filter leaves them).
    const TexelValue& min_value() const { return min_; }
    const TexelValue& max_value() const { return max_; }
    size_t memory_bytes() const;

private:
    struct Level {
        int width, height;
        size_t offset;  // of texel (0, 0), in values
    };
    int wrap(int i, int n) const;
    bool is_colour(int channel) const { return encoding_ == TexelEncoding::Srgb8 && channel < colour_channels_; }
    void store(size_t index, int channel, float linear);
    void build_level(const Level& from, const Level& to, int threads);
    void find_range();

    std::vector<Level> levels_;
    std::vector<uint8_t> bytes_;
    std::vector<float> floats_;
    TexelEncoding encoding_;
    WrapMode wrap_;
    int channels_, colour_channels_;
    TexelValue min_, max_;
};

}  // namespace fiiray
