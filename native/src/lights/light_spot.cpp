// A spot lamp: a point lamp whose intensity is confined to a cone. Two falloff conventions:
// Mitsuba's (full intensity out to `beamWidth`, then falling linearly in angle to zero at
// `cutoffAngle`) and Blender's (`blend` in [0, 1]: a smoothstep over the cosine, from the cone's
// edge inwards over blend * (1 - cos cutoff)). Angles are half-angles from the axis, in degrees.
// An optional texture (`pattern`) is projected as a slide: seen from the lamp along its axis, upright with
// `up` at the top, its edges on the square that circumscribes the cone's circle at unit distance
// (Mitsuba's uv for a spot's texture, up to its lookat frame's orientation).
#include <cmath>
#include <stdexcept>
#include "fiiray/light_types.h"
#include "fiiray/sampling.h"
#include "fiiray/texture.h"

namespace fiiray {
namespace {

constexpr float kDegrees = kPi / 180;

class SpotLight final : public Light {
public:
    SpotLight(Vec3 position, Frame frame, Spectrum intensity, SpectrumInput texture, float cutoff, float beam,
              float blend)
        : Light(LightType::DeltaPosition),
          p_(position),
          frame_(frame),
          intensity_(intensity),
          texture_(std::move(texture)),
          cutoff_(cutoff),
          beam_(beam),
          blend_(blend),
          cos_cutoff_(std::cos(cutoff)),
          inv_tan_cutoff_(1 / std::tan(cutoff)) {}

    const char* name() const override { return "spot"; }

    // Relative intensity toward unit direction w (world space).
    float falloff(const Vec3& w) const {
        float c = dot(w, frame_.n);
        if (c <= cos_cutoff_) return 0;
        if (blend_ >= 0) {
            float smooth = (1 - cos_cutoff_) * blend_;
            float t = c - cos_cutoff_;
            if (t >= smooth || smooth == 0) return 1;
            float x = t / smooth;
            return x * x * (3 - 2 * x);
        }
        float theta = std::acos(std::min(c, 1.0f));
        if (theta <= beam_) return 1;
        return (cutoff_ - theta) / (cutoff_ - beam_);
    }

    // Radiant intensity toward unit direction w inside the cone.
    Spectrum emitted(const Vec3& w, float falloff) const {
        if (texture_.is_constant()) return intensity_ * texture_.max_value() * falloff;
        Vec3 local = frame_.to_local(w);
        float scale = 0.5f * inv_tan_cutoff_ / local.z;
        TextureEvalContext ctx{{0.5f + local.x * scale, 0.5f + local.y * scale}, 0, 0, local};
        return intensity_ * texture_.eval(ctx) * falloff;
    }

    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU&) const override {
        return point_lamp_li(p_, ctx, [&](const Vec3& w) {
            float f = falloff(w);
            return f == 0 ? Spectrum() : emitted(w, f);
        });
    }

    float pdf_li(const LightSampleContext&, const Vec3&, const Vec3&, const Vec3&) const override { return 0; }

    std::optional<LightLeSample> sample_le(const LightU&, Vec2 u_dir, float) const override {
        Vec3 w = frame_.to_world(sample_uniform_cone(u_dir, cos_cutoff_));
        float f = falloff(w);
        if (f == 0) return std::nullopt;
        LightLeSample s;
        s.ray = {p_, w, kInf};
        s.p = p_;
        s.radiance = emitted(w, f);
        s.pdf_pos = 1;
        s.pdf_dir = uniform_cone_pdf(cos_cutoff_);
        return s;
    }

    void pdf_le(const Vec3&, const Vec3&, const Vec3& d, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = 1;  // a delta position, counted as certain like sample_le's
        pdf_dir = dot(d, frame_.n) > cos_cutoff_ ? uniform_cone_pdf(cos_cutoff_) : 0.0f;
    }

    std::optional<LightBounds> bounds() const override {
        LightBounds b;
        b.box.extend(p_);
        b.phi = power();
        b.w = frame_.n;
        b.cos_theta_o = 1;             // one axis ...
        b.cos_theta_e = cos_cutoff_;  // ... and nothing leaves outside the cone about it
        return b;
    }

    // Exact for the hard cone; the falloff is approximated by the middle of its band, and a
    // texture by its brightest texel: both only affect how often the lamp is chosen.
    float power() const override {
        float cos_inner = blend_ >= 0 ? cos_cutoff_ + (1 - cos_cutoff_) * blend_ : std::cos(beam_);
        return 2 * kPi * luminance(intensity_ * texture_.max_value()) * (1 - 0.5f * (cos_cutoff_ + cos_inner));
    }

private:
    Vec3 p_;
    Frame frame_;  // n: the axis; t: the texture's up
    Spectrum intensity_;
    SpectrumInput texture_;
    float cutoff_, beam_, blend_, cos_cutoff_, inv_tan_cutoff_;
};

}  // namespace

namespace {

const ParamSpec& cutoff_param() {
    static const ParamSpec p = number_param("cutoffAngle", 20.0, 1e-3, 90.0, "half-angle of the cone, degrees");
    return p;
}
const ParamSpec& beam_param() {
    static const ParamSpec p = number_param("beamWidth", 0.0, 0.0, 90.0, "half-angle of full intensity (Mitsuba's falloff), degrees")
                                   .derived("three quarters of cutoffAngle");
    return p;
}
const ParamSpec& texture_param() {
    static const ParamSpec p =
        colour_param("pattern", 1.0f, 0.0f, 1e12f, "a texture the lamp projects like a slide, multiplying its intensity")
            .textured();
    return p;
}
const ParamSpec& blend_param() {
    static const ParamSpec p = number_param("blend", 0.0, 0.0, 1.0, "Blender's spot blend: a smoothstep over this share of the cone")
                                   .derived("unset: Mitsuba's falloff (beamWidth)");
    return p;
}

std::shared_ptr<Light> make_spot(const ParamMap& p) {
    Vec3 position = p.vector(light_position_param());
    Frame frame = lamp_aim(p, position, "spot light");
    float cutoff = float(p.number(cutoff_param())) * kDegrees;
    std::optional<double> beam = p.number_if_given(beam_param()), blend = p.number_if_given(blend_param());
    if (beam && blend)
        throw std::invalid_argument("spot light: 'beamWidth' (Mitsuba's falloff) and 'blend' (Blender's) exclude each other");
    float beam_rad = beam ? float(*beam) * kDegrees : 0.75f * cutoff;
    if (beam_rad > cutoff) throw std::invalid_argument("spot light: 'beamWidth' must not exceed 'cutoffAngle'");
    return std::make_shared<SpotLight>(position, frame, p.colour(intensity_param()), p.colour_input(texture_param()),
                                       cutoff, beam_rad, blend ? float(*blend) : -1.0f);
}

}  // namespace

const DeclaredLight& spot_light() {
    static const DeclaredLight type{
        {"light", "spot", "a point lamp whose light is confined to a cone",
         {light_position_param(), aim_direction_param(), aim_target_param(), intensity_param(), cutoff_param(),
          beam_param(), blend_param(), texture_param(), aim_up_param()}},
        make_spot};
    return type;
}

}  // namespace fiiray
