// Each level halves the previous one (rounding down, never below one texel) by a box filter
// over the source texels it covers, computed in linear values; sRGB levels are re-encoded to the
// nearest code. Level 0 is the image as given; the levels are built from each other, decoding
// texels on the fly, so no float copy of the image is ever made.
#include "fiiray/mipmap.h"
#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <thread>
#include "fiiray/threads.h"

namespace fiiray {
namespace {

float srgb_to_linear(float v) { return v <= 0.04045f ? v / 12.92f : std::pow((v + 0.055f) / 1.055f, 2.4f); }

const std::array<float, 256>& srgb_table() {
    static const std::array<float, 256> table = [] {
        std::array<float, 256> t{};
        for (int i = 0; i < 256; ++i) t[size_t(i)] = srgb_to_linear(float(i) / 255.0f);
        return t;
    }();
    return table;
}

uint8_t quantise(float v) { return static_cast<uint8_t>(std::lround(std::clamp(v, 0.0f, 1.0f) * 255.0f)); }

// Linear values of the 255 midpoints between consecutive 8-bit sRGB codes: a value encodes to
// the code whose interval holds it, which rounds to the nearest code in linear terms.
const std::array<float, 255>& srgb_midpoints() {
    static const std::array<float, 255> table = [] {
        std::array<float, 255> t{};
        for (int i = 0; i < 255; ++i) t[size_t(i)] = 0.5f * (srgb_table()[size_t(i)] + srgb_table()[size_t(i) + 1]);
        return t;
    }();
    return table;
}

// The nearest 8-bit sRGB code (in linear terms) to a linear value: a first guess from a table
// over [0, 1], then the midpoints settle it.
uint8_t encode_srgb(float v) {
    static const std::array<uint8_t, 4097> guess = [] {
        std::array<uint8_t, 4097> g{};
        const std::array<float, 255>& mid = srgb_midpoints();
        for (int i = 0; i <= 4096; ++i)
            g[size_t(i)] = uint8_t(std::upper_bound(mid.begin(), mid.end(), float(i) / 4096) - mid.begin());
        return g;
    }();
    const std::array<float, 255>& mid = srgb_midpoints();
    int code = guess[size_t(std::clamp(v, 0.0f, 1.0f) * 4096)];
    while (code < 255 && v > mid[size_t(code)]) ++code;
    while (code > 0 && v <= mid[size_t(code) - 1]) --code;
    return uint8_t(code);
}

// Runs body(y0, y1) over row blocks of [0, rows) on up to `threads` threads; small jobs run here.
template <typename Body>
void parallel_rows(int rows, size_t work, int threads, const Body& body) {
    int n = std::min(resolve_threads(threads), std::max(1, int(work / 65536)));
    n = std::min(n, rows);
    if (n <= 1) return body(0, rows);
    std::vector<std::thread> pool;
    for (int i = 0; i < n; ++i) pool.emplace_back([&, i] { body(rows * i / n, rows * (i + 1) / n); });
    for (std::thread& t : pool) t.join();
}

}  // namespace

MipMap::MipMap(const ImageData& image, WrapMode wrap, int threads)
    : encoding_(image.encoding), wrap_(wrap), channels_(image.channels),
      colour_channels_(image.channels >= 3 ? 3 : 1) {
    const int w = image.width, h = image.height, c = image.channels;
    if (w <= 0 || h <= 0 || c < 1 || c > 4) throw std::invalid_argument("a texture needs 1 to 4 channels and at least one texel");
    const size_t count = size_t(w) * size_t(h) * size_t(c);
    const bool floats = encoding_ == TexelEncoding::Float32;
    if (!(floats ? image.floats != nullptr : image.bytes != nullptr))
        throw std::invalid_argument("the texture's pixels are missing");
    // The whole pyramid's storage at once, so the figure memory_bytes() gives is what it holds.
    levels_.push_back({w, h, 0});
    size_t total = count;
    for (int lw = w, lh = h; lw > 1 || lh > 1;) {
        lw = std::max(1, lw / 2), lh = std::max(1, lh / 2);
        levels_.push_back({lw, lh, total});
        total += size_t(lw) * size_t(lh) * size_t(c);
    }
    if (floats) {
        floats_.resize(total);
        std::copy(image.floats, image.floats + count, floats_.begin());
        for (size_t i = 0; i < count; ++i)
            if (!std::isfinite(floats_[i])) throw std::invalid_argument("the texture has NaN or infinite texels; repair the image");
    } else {
        bytes_.resize(total);
        std::copy(image.bytes, image.bytes + count, bytes_.begin());
    }
    find_range();
    for (size_t k = 1; k < levels_.size(); ++k) build_level(levels_[k - 1], levels_[k], threads);
}

void MipMap::store(size_t index, int channel, float linear) {
    if (encoding_ == TexelEncoding::Float32) {
        floats_[index] = linear;
    } else if (is_colour(channel)) {
        bytes_[index] = encode_srgb(linear);
    } else {
        bytes_[index] = quantise(linear);
    }
}

void MipMap::find_range() {
    const Level& l = levels_[0];
    const size_t texels = size_t(l.width) * size_t(l.height);
    const size_t c = size_t(channels_);
    for (int k = 0; k < channels_; ++k) min_.c[k] = kInf, max_.c[k] = -kInf;
    if (encoding_ == TexelEncoding::Float32) {
        for (size_t i = 0; i < texels; ++i)
            for (size_t k = 0; k < c; ++k) {
                min_.c[k] = std::min(min_.c[k], floats_[i * c + k]);
                max_.c[k] = std::max(max_.c[k], floats_[i * c + k]);
            }
        return;
    }
    // Codes first (decoding is monotonic), values after.
    uint8_t lo[4] = {255, 255, 255, 255}, hi[4] = {0, 0, 0, 0};
    for (size_t i = 0; i < texels; ++i)
        for (size_t k = 0; k < c; ++k) {
            lo[k] = std::min(lo[k], bytes_[i * c + k]);
            hi[k] = std::max(hi[k], bytes_[i * c + k]);
        }
    for (int k = 0; k < channels_; ++k) {
        min_.c[k] = is_colour(k) ? srgb_table()[lo[k]] : float(lo[k]) / 255.0f;
        max_.c[k] = is_colour(k) ? srgb_table()[hi[k]] : float(hi[k]) / 255.0f;
    }
}

void MipMap::build_level(const Level& from, const Level& to, int threads) {
    const int c = channels_;
    // 8-bit channels decode by table: sRGB for colour, code / 255 for the rest.
    static const std::array<float, 256> linear8 = [] {
        std::array<float, 256> t{};
        for (int i = 0; i < 256; ++i) t[size_t(i)] = float(i) / 255.0f;
        return t;
    }();
    const float* table[4];
    for (int k = 0; k < 4; ++k) table[k] = is_colour(k) ? srgb_table().data() : linear8.data();
    const bool floats = encoding_ == TexelEncoding::Float32;
    const size_t work = size_t(to.width) * size_t(to.height) * size_t(c);
    parallel_rows(to.height, work, threads, [&](int y_begin, int y_end) {
        for (int y = y_begin; y < y_end; ++y) {
            int y0 = y * from.height / to.height, y1 = std::max(y0 + 1, ((y + 1) * from.height + to.height - 1) / to.height);
            for (int x = 0; x < to.width; ++x) {
                int x0 = x * from.width / to.width, x1 = std::max(x0 + 1, ((x + 1) * from.width + to.width - 1) / to.width);
                float sum[4] = {0, 0, 0, 0};
                for (int sy = y0; sy < y1; ++sy) {
                    size_t row = from.offset + size_t(sy) * size_t(from.width) * size_t(c);
                    for (int sx = x0; sx < x1; ++sx) {
                        size_t i = row + size_t(sx) * size_t(c);
                        if (floats)
                            for (int k = 0; k < c; ++k) sum[k] += floats_[i + size_t(k)];
                        else
                            for (int k = 0; k < c; ++k) sum[k] += table[k][bytes_[i + size_t(k)]];
                    }
                }
                float inv = 1.0f / float((y1 - y0) * (x1 - x0));
                size_t out = to.offset + (size_t(y) * size_t(to.width) + size_t(x)) * size_t(c);
                for (int k = 0; k < c; ++k) store(out + size_t(k), k, sum[k] * inv);
            }
        }
    });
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
