// A checkerboard of two colours, one 2 x 2 square pattern per unit of (s, t) as Mitsuba's
// checkerboard, with `color0` where both coordinates fall in the same half. Lookups are box
// filtered over the footprint in closed form (the square wave's integral is a triangle wave), so
// a board receding to the horizon converges to the colours' mean instead of aliasing.
#include <cmath>
#include "fiiray/texture_mapping.h"
#include "fiiray/texture_types.h"

namespace fiiray {
namespace {

// Integral from 0 to x of the wave that is +1 on [0, 0.5) and -1 on [0.5, 1) (period 1).
double square_wave_integral(double x) {
    double f = x - std::floor(x);
    return f < 0.5 ? f : 1 - f;
}

// The wave's mean over [x - w/2, x + w/2].
float filtered_square_wave(float x, float w) {
    if (w < 1e-6f) return (x - std::floor(x)) < 0.5f ? 1.0f : -1.0f;
    double h = 0.5 * double(w);
    return static_cast<float>((square_wave_integral(x + h) - square_wave_integral(x - h)) / double(w));
}

class Checkerboard final : public Texture {
public:
    Checkerboard(const Spectrum& c0, const Spectrum& c1, TextureMapping mapping)
        : c0_(c0), c1_(c1), mapping_(mapping) {}

    Spectrum eval(const TextureEvalContext& ctx) const override {
        TextureCoordinates tc = mapping_.map(ctx);
        // +1 where both waves agree (color0), -1 where they differ.
        float agree = filtered_square_wave(tc.st.x, tc.width) * filtered_square_wave(tc.st.y, tc.width);
        float w0 = 0.5f * (1 + agree);
        return c0_ * w0 + c1_ * (1 - w0);
    }
    Spectrum min_value() const override { return vmin(c0_, c1_); }
    Spectrum max_value() const override { return vmax(c0_, c1_); }

private:
    Spectrum c0_, c1_;
    TextureMapping mapping_;
};

}  // namespace

const TextureType& checkerboard_texture() {
    static const ParamSpec color0 = colour_param("color0", 0.4f, -1e9f, 1e9f, "the squares where u and v fall in the same half");
    static const ParamSpec color1 = colour_param("color1", 0.2f, -1e9f, 1e9f, "the other squares");
    static const TextureType type{
        {"texture", "checkerboard", "two colours in squares, one 2 × 2 pattern per unit of uv", [] {
             std::vector<ParamSpec> params = {color0, color1};
             for (const ParamSpec& p : TextureMapping::params()) params.push_back(p);
             return params;
         }()},
        [](const ParamMap& p, ImageData*) -> TexturePtr {
            return std::make_shared<Checkerboard>(p.colour(color0), p.colour(color1), TextureMapping(p));
        }};
    return type;
}

}  // namespace fiiray
