// A directional light, such as the sun: `irradiance` (W/m^2 per channel, on a surface facing
// it) arriving along `direction` (the way the light travels). With an angular diameter `angle`
// (degrees) it is a disk of uniform radiance in the sky that camera rays and mirrors see; with
// none it is a delta direction that only next-event estimation and light paths reach.
#include <cmath>
#include <stdexcept>
#include "fiiray/light_at_infinity.h"
#include "fiiray/light_types.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class DirectionalLight final : public LightAtInfinity {
public:
    DirectionalLight(Vec3 direction, Spectrum irradiance, float half_angle)
        : LightAtInfinity(half_angle > 0 ? LightType::Infinite : LightType::DeltaDirection),
          frame_(-normalize(direction)),
          irradiance_(irradiance),
          cos_max_(std::cos(half_angle)) {
        // Uniform radiance L over a cone of half-angle a gives irradiance L pi sin^2(a) at
        // normal incidence.
        float sin_a = std::sin(half_angle);
        radiance_ = half_angle > 0 ? irradiance / (kPi * sin_a * sin_a) : Spectrum();
    }

    const char* name() const override { return "directional"; }


    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU& u) const override {
        LightLiSample s;
        if (type() == LightType::DeltaDirection) {
            s.wi = frame_.n;
            s.radiance = irradiance_;
            s.pdf = 1;
        } else {
            s.wi = frame_.to_world(sample_uniform_cone(u.u, cos_max_));
            s.radiance = radiance_;
            s.pdf = uniform_cone_pdf(cos_max_);
        }
        s.p = far_point(s.wi);
        s.at_infinity = true;
        return s;
    }

    float pdf_li(const LightSampleContext&, const Vec3& wi, const Vec3&, const Vec3&) const override {
        return type() == LightType::Infinite && in_disk(wi) ? uniform_cone_pdf(cos_max_) : 0.0f;
    }

    Spectrum le(const Vec3& d) const override { return in_disk(d) ? radiance_ : Spectrum(); }

    std::optional<LightLeSample> sample_le(const LightU& u_pos, Vec2 u_dir, float) const override {
        LightLeSample s;
        Vec3 wi = frame_.n;
        s.radiance = irradiance_;
        s.pdf_dir = 1;
        if (type() == LightType::Infinite) {
            wi = frame_.to_world(sample_uniform_cone(u_dir, cos_max_));
            s.radiance = radiance_;
            s.pdf_dir = uniform_cone_pdf(cos_max_);
        }
        s.ray = disk_ray(wi, u_pos.u);
        s.p = s.ray.o;
        s.pdf_pos = disk_pdf();
        return s;
    }

    void pdf_le(const Vec3&, const Vec3&, const Vec3& d, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = disk_pdf();
        pdf_dir = type() == LightType::DeltaDirection ? 1.0f : pdf_li({}, -d, {}, {});  // a delta counts as certain
    }

    float power() const override { return kPi * scene_radius() * scene_radius() * luminance(irradiance_); }

private:
    bool in_disk(const Vec3& wi) const { return type() == LightType::Infinite && dot(wi, frame_.n) >= cos_max_; }

    Frame frame_;  // n: toward the light
    Spectrum irradiance_, radiance_;
    float cos_max_;
};

}  // namespace

namespace {

ParamSpec travel_param() {
    ParamSpec p = optional_vector_param("direction", "the way the light travels", "");
    p.fallback = Vec3(0, 0, -1);
    p.default_doc.clear();
    return p;
}

}  // namespace

const DeclaredLight& directional_light() {
    static const DeclaredLight type{
        {"light", "directional", "light from one direction, such as the sun; with an angle, a visible disk",
         {travel_param(), colour_param("irradiance", 1.0f, 0.0f, 1e12f, "W/m^2 per channel on a surface facing it"),
          number_param("angle", 0.0, 0.0, 180.0, "angular diameter of the disk, degrees (0: a delta direction)")}},
        [](const ParamMap& p) -> std::shared_ptr<Light> {
            const TypeSchema& s = directional_light().schema;
            Vec3 direction = p.vector(s.params[0]);
            if (!(length(direction) > 0)) throw std::invalid_argument("directional light: its direction is zero");
            float angle = float(p.number(s.params[2]));
            return std::make_shared<DirectionalLight>(direction, p.colour(s.params[1]), 0.5f * angle * kPi / 180);
        }};
    return type;
}

}  // namespace fiiray
