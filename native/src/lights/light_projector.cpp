// A projector: a point lamp throwing a texture through a rectangular frustum, as a slide
// projector does (Mitsuba's projector, the reciprocal of a perspective camera). The image plane
// lies at unit distance along the axis, `fov` wide and fov / aspect high; a plane facing the
// projector at distance z receives irradiance E = irradiance * pattern(uv) / z^2, uniform for a
// uniform pattern. Its intensity is therefore irradiance * pattern / cos^3 of the angle to the
// axis. Seen from the lamp the image is upright with `up` at its top (uv (0, 0) bottom left).
#include <cmath>
#include <stdexcept>
#include "fiiray/light_types.h"
#include "fiiray/texture.h"

namespace fiiray {
namespace {

constexpr float kDegrees = kPi / 180;

class ProjectorLight final : public Light {
public:
    ProjectorLight(Vec3 position, Frame frame, Spectrum irradiance, SpectrumInput pattern, float half_width,
                   float half_height)
        : Light(LightType::DeltaPosition),
          p_(position),
          frame_(frame),
          irradiance_(irradiance),
          pattern_(std::move(pattern)),
          half_width_(half_width),
          half_height_(half_height) {}

    const char* name() const override { return "projector"; }

    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU&) const override {
        return point_lamp_li(p_, ctx, [&](const Vec3& w) { return intensity(w); });
    }

    float pdf_li(const LightSampleContext&, const Vec3&, const Vec3&, const Vec3&) const override { return 0; }

    // Directions uniform over the image plane: the density 1 / (A cos^3) cancels the intensity's
    // 1 / cos^3, so each sample carries irradiance * pattern * A.
    std::optional<LightLeSample> sample_le(const LightU&, Vec2 u_dir, float) const override {
        Vec3 local((2 * u_dir.x - 1) * half_width_, (2 * u_dir.y - 1) * half_height_, 1);
        Vec3 w = frame_.to_world(normalize(local));
        Spectrum i = intensity(w);
        if (is_black(i)) return std::nullopt;
        LightLeSample s;
        s.ray = {p_, w, kInf};
        s.p = p_;
        s.radiance = i;
        s.pdf_pos = 1;
        s.pdf_dir = direction_pdf(w);
        return s;
    }

    void pdf_le(const Vec3&, const Vec3&, const Vec3& d, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = 1;  // a delta position, counted as certain like sample_le's
        pdf_dir = direction_pdf(d);
    }

    std::optional<LightBounds> bounds() const override {
        LightBounds b;
        b.box.extend(p_);
        b.phi = power();
        b.w = frame_.n;
        b.cos_theta_o = 1;  // one axis, and nothing leaves outside the frustum's corners
        b.cos_theta_e = 1 / std::sqrt(1 + half_width_ * half_width_ + half_height_ * half_height_);
        return b;
    }

    // The pattern's brightest value stands for its mean: it only decides how often the lamp is
    // chosen.
    float power() const override { return luminance(irradiance_ * pattern_.max_value()) * plane_area(); }

private:
    float plane_area() const { return 4 * half_width_ * half_height_; }

    // Where unit direction w (world) crosses the image plane, in the lamp's frame; z <= 0 or
    // outside the image: no point.
    std::optional<Vec2> plane_point(const Vec3& w) const {
        Vec3 local = frame_.to_local(w);
        if (!(local.z > 0)) return std::nullopt;
        Vec2 q(local.x / local.z, local.y / local.z);
        if (std::fabs(q.x) > half_width_ || std::fabs(q.y) > half_height_) return std::nullopt;
        return q;
    }

    Spectrum intensity(const Vec3& w) const {
        std::optional<Vec2> q = plane_point(w);
        if (!q) return {};
        float cos_t = dot(w, frame_.n);
        TextureEvalContext ctx{{0.5f + 0.5f * q->x / half_width_, 0.5f + 0.5f * q->y / half_height_}, 0, 0,
                               frame_.to_local(w)};
        return irradiance_ * pattern_.eval(ctx) / (cos_t * cos_t * cos_t);
    }

    float direction_pdf(const Vec3& w) const {
        if (!plane_point(w)) return 0;
        float cos_t = dot(w, frame_.n);
        return 1 / (plane_area() * cos_t * cos_t * cos_t);
    }

    Vec3 p_;
    Frame frame_;  // s: right, t: up, n: the axis
    Spectrum irradiance_;
    SpectrumInput pattern_;
    float half_width_, half_height_;  // of the image plane at unit distance
};

const ParamSpec& irradiance_param() {
    static const ParamSpec p = colour_param("irradiance", 1.0f, 0.0f, 1e12f,
                                            "W/m^2 per channel on a plane facing the lamp at unit distance, times the pattern");
    return p;
}
const ParamSpec& pattern_param() {
    static const ParamSpec p =
        colour_param("pattern", 1.0f, 0.0f, 1e12f, "the texture the lamp projects over its frame").textured();
    return p;
}
const ParamSpec& fov_param() {
    static const ParamSpec p = number_param("fov", 40.0, 1e-3, 179.0, "horizontal field of view, degrees");
    return p;
}
const ParamSpec& aspect_param() {
    static const ParamSpec p = number_param("aspect", 1.0, 1e-3, 1e3, "the frame's width over its height (the image's)");
    return p;
}

std::shared_ptr<Light> make_projector(const ParamMap& p) {
    Vec3 position = p.vector(light_position_param());
    Frame frame = lamp_aim(p, position, "projector");
    float half_width = std::tan(0.5f * float(p.number(fov_param())) * kDegrees);
    float half_height = half_width / float(p.number(aspect_param()));
    return std::make_shared<ProjectorLight>(position, frame, p.colour(irradiance_param()),
                                            p.colour_input(pattern_param()), half_width, half_height);
}

}  // namespace

const DeclaredLight& projector_light() {
    static const DeclaredLight type{
        {"light", "projector", "a point lamp projecting a texture through a rectangular frame, as a slide projector does",
         {light_position_param(), aim_direction_param(), aim_target_param(), aim_up_param(), irradiance_param(),
          pattern_param(), fov_param(), aspect_param()}},
        make_projector};
    return type;
}

}  // namespace fiiray
