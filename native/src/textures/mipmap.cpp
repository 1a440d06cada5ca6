// Each level halves the previous one (rounding down, never below one texel) by a box filter
// over the source texels it covers, computed in linear values; sRGB levels are re-encoded.
#include "fiiray/mipmap.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace fiiray {
namespace {

float srgb_to_linear(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

float linear_to_srgb(float v) { return v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f; }

const std::array<float, 256>& srgb_table() {
    static const std::array<float, 256> table = [] {
        std::array<float, 256> t{};
        for (int i = 0; i < 256; ++i) t[size_t(i)] = srgb_to_linear(float(i) / 255.0f);
        return t;
    }();
    return table;
}

uint8_t quantise(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

}  // namespace

MipMap::MipMap(ImageData image, WrapMode wrap)
    : encoding_(image.encoding), wrap_(wrap), channels_(image.channels),
      colour_channels_(image.channels >= 3 ? 3 : 1) {
    const int w = image.width, h = image.height, c = image.channels;
    if (w <= 0 || h <= 0 || c < 1 || c > 4) throw std::invalid_argument("a texture needs 1 to 4 channels and at least one texel");
    const size_t count = size_t(w) * size_t(h) * size_t(c);
    if ((encoding_ == TexelEncoding::Float32 ? image.floats.size() : image.bytes.size()) != count)
        throw std::invalid_argument("the texture's pixel buffer does not match its size");

    std::vector<float> linear(count);
    if (encoding_ == TexelEncoding::Float32) {
        linear = image.floats;
        for (float v : linear)
            if (!std::isfinite(v)) throw std::invalid_argument("the texture has NaN or infinite texels; repair the image");
        floats_ = std::move(image.floats);
    } else {
        for (size_t i = 0; i < count; ++i) {
            bool colour = encoding_ == TexelEncoding::Srgb8 && int(i % size_t(c)) < colour_channels_;
            linear[i] = colour ? srgb_table()[image.bytes[i]] : float(image.bytes[i]) / 255.0f;
        }
        bytes_ = std::move(image.bytes);
    }
    // The whole pyramid's storage at once, so the figure memory_bytes() gives is what it holds.
    size_t total = 0;
    for (int lw = w, lh = h;; lw = std::max(1, lw / 2), lh = std::max(1, lh / 2)) {
        total += size_t(lw) * size_t(lh) * size_t(c);
        if (lw == 1 && lh == 1) break;
    }
    if (encoding_ == TexelEncoding::Float32) floats_.reserve(total);
    else bytes_.reserve(total);
    levels_.push_back({w, h, 0});
    for (int k = 0; k < c; ++k) min_.c[k] = kInf, max_.c[k] = -kInf;
    for (size_t i = 0; i < count; ++i) {
        int k = int(i % size_t(c));
        min_.c[k] = std::min(min_.c[k], linear[i]);
        max_.c[k] = std::max(max_.c[k], linear[i]);
    }

    std::vector<float> next;
    for (int lw = w, lh = h; lw > 1 || lh > 1;) {
        int nw = std::max(1, lw / 2), nh = std::max(1, lh / 2);
        next.assign(size_t(nw) * size_t(nh) * size_t(c), 0.0f);
        for (int y = 0; y < nh; ++y) {
            int y0 = y * lh / nh, y1 = std::max(y0 + 1, ((y + 1) * lh + nh - 1) / nh);
            for (int x = 0; x < nw; ++x) {
                int x0 = x * lw / nw, x1 = std::max(x0 + 1, ((x + 1) * lw + nw - 1) / nw);
                float* out = &next[(size_t(y) * size_t(nw) + size_t(x)) * size_t(c)];
                for (int sy = y0; sy < y1; ++sy)
                    for (int sx = x0; sx < x1; ++sx)
                        for (int k = 0; k < c; ++k) out[k] += linear[(size_t(sy) * size_t(lw) + size_t(sx)) * size_t(c) + size_t(k)];
                float inv = 1.0f / float((y1 - y0) * (x1 - x0));
                for (int k = 0; k < c; ++k) out[k] *= inv;
            }
        }
        append_level(nw, nh, next);
        linear.swap(next);
        lw = nw, lh = nh;
    }
}

void MipMap::append_level(int width, int height, const std::vector<float>& linear) {
    if (encoding_ == TexelEncoding::Float32) {
        levels_.push_back({width, height, floats_.size()});
        floats_.insert(floats_.end(), linear.begin(), linear.end());
        return;
    }
    levels_.push_back({width, height, bytes_.size()});
    for (size_t i = 0; i < linear.size(); ++i) {
        bool colour = encoding_ == TexelEncoding::Srgb8 && int(i % size_t(channels_)) < colour_channels_;
        bytes_.push_back(quantise(colour ? linear_to_srgb(linear[i]) : linear[i]));
    }
}

int MipMap::wrap(int i, int n) const {
    switch (wrap_) {
        case WrapMode::Repeat: return ((i % n) + n) % n;
        case WrapMode::Clamp: return std::clamp(i, 0, n - 1);
        case WrapMode::Mirror: {
            int period = ((i % (2 * n)) + 2 * n) % (2 * n);
            return period < n ? period : 2 * n - 1 - period;
        }
    }
    return 0;
}

TexelValue MipMap::texel(int level, int x, int y) const {
    const Level& l = levels_[size_t(level)];
    size_t i = l.offset + (size_t(wrap(y, l.height)) * size_t(l.width) + size_t(wrap(x, l.width))) * size_t(channels_);
    TexelValue v;
    if (encoding_ == TexelEncoding::Float32) {
        for (int k = 0; k < channels_; ++k) v.c[k] = floats_[i + size_t(k)];
    } else if (encoding_ == TexelEncoding::Srgb8) {
        for (int k = 0; k < channels_; ++k)
            v.c[k] = k < colour_channels_ ? srgb_table()[bytes_[i + size_t(k)]] : float(bytes_[i + size_t(k)]) / 255.0f;
    } else {
        for (int k = 0; k < channels_; ++k) v.c[k] = float(bytes_[i + size_t(k)]) / 255.0f;
    }
    return v;
}

TexelValue MipMap::nearest(Vec2 st) const {
    // floor of a huge coordinate may not fit an int: such lookups are meaningless anyway.
    float x = std::clamp(std::floor(st.x * float(width())), -1e9f, 1e9f);
    float y = std::clamp(std::floor((1 - st.y) * float(height())), -1e9f, 1e9f);
    return texel(0, int(x), int(y));
}

TexelValue MipMap::bilinear(int level, Vec2 st) const {
    const Level& l = levels_[size_t(level)];
    float x = std::clamp(st.x * float(l.width) - 0.5f, -1e9f, 1e9f);
    float y = std::clamp((1 - st.y) * float(l.height) - 0.5f, -1e9f, 1e9f);
    float fx = std::floor(x), fy = std::floor(y);
    float dx = x - fx, dy = y - fy;
    int ix = int(fx), iy = int(fy);
    TexelValue a = texel(level, ix, iy), b = texel(level, ix + 1, iy), c = texel(level, ix, iy + 1),
               d = texel(level, ix + 1, iy + 1);
    TexelValue v;
    for (int k = 0; k < channels_; ++k)
        v.c[k] = (1 - dy) * ((1 - dx) * a.c[k] + dx * b.c[k]) + dy * ((1 - dx) * c.c[k] + dx * d.c[k]);
    return v;
}

void MipMap::bilinear_gradient(Vec2 st, TexelValue& d_ds, TexelValue& d_dt) const {
    const Level& l = levels_[0];
    float x = std::clamp(st.x * float(l.width) - 0.5f, -1e9f, 1e9f);
    float y = std::clamp((1 - st.y) * float(l.height) - 0.5f, -1e9f, 1e9f);
    float fx = std::floor(x), fy = std::floor(y);
    float dx = x - fx, dy = y - fy;
    int ix = int(fx), iy = int(fy);
    TexelValue a = texel(0, ix, iy), b = texel(0, ix + 1, iy), c = texel(0, ix, iy + 1), d = texel(0, ix + 1, iy + 1);
    // x grows with s; y grows as t falls (row 0 is the top).
    for (int k = 0; k < channels_; ++k) {
        d_ds.c[k] = float(l.width) * ((1 - dy) * (b.c[k] - a.c[k]) + dy * (d.c[k] - c.c[k]));
        d_dt.c[k] = -float(l.height) * ((1 - dx) * (c.c[k] - a.c[k]) + dx * (d.c[k] - b.c[k]));
    }
}

float MipMap::level_for(float width) const {
    float texels = width * float(std::max(levels_[0].width, levels_[0].height));
    if (!(texels > 1)) return 0;  // also NaN
    return std::min(std::log2(texels), float(levels() - 1));
}

TexelValue MipMap::trilinear(Vec2 st, float width) const {
    float level = level_for(width);
    int lo = int(level);
    float f = level - float(lo);
    if (f == 0 || lo + 1 >= levels()) return bilinear(lo, st);
    TexelValue a = bilinear(lo, st), b = bilinear(lo + 1, st);
    for (int k = 0; k < channels_; ++k) a.c[k] += f * (b.c[k] - a.c[k]);
    return a;
}

size_t MipMap::memory_bytes() const {
    return bytes_.capacity() + floats_.capacity() * sizeof(float) + levels_.capacity() * sizeof(Level);
}

}  // namespace fiiray
