// A point lamp of uniform intensity (W/sr per channel). It cannot be hit: only next-event
// estimation and light paths see it.
#include "fiiray/light_types.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class PointLight final : public Light {
public:
    PointLight(Vec3 position, Spectrum intensity) : Light(LightType::DeltaPosition), p_(position), intensity_(intensity) {}

    const char* name() const override { return "point"; }

    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU&) const override {
        return point_lamp_li(p_, ctx, [&](const Vec3&) { return intensity_; });
    }

    float pdf_li(const LightSampleContext&, const Vec3&, const Vec3&, const Vec3&) const override { return 0; }

    std::optional<LightLeSample> sample_le(const LightU&, Vec2 u_dir, float) const override {
        LightLeSample s;
        s.ray = {p_, sample_uniform_sphere(u_dir), kInf};
        s.p = p_;
        s.radiance = intensity_;
        s.pdf_pos = 1;
        s.pdf_dir = uniform_sphere_pdf();
        return s;
    }

    void pdf_le(const Vec3&, const Vec3&, const Vec3&, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = 1;  // a delta position, counted as certain like sample_le's
        pdf_dir = uniform_sphere_pdf();
    }

    std::optional<LightBounds> bounds() const override {
        LightBounds b;
        b.box.extend(p_);
        b.phi = power();
        b.cos_theta_o = -1;  // every direction
        b.cos_theta_e = 0;
        return b;
    }

    float power() const override { return 4 * kPi * luminance(intensity_); }

private:
    Vec3 p_;
    Spectrum intensity_;
};

}  // namespace

ParamSpec light_position_param() { return vector_param("position", "where the lamp is"); }

ParamSpec intensity_param() {
    return colour_param("intensity", 1.0f, 0.0f, 1e12f, "radiant intensity, W/sr per channel");
}

ParamSpec optional_vector_param(std::string name, std::string doc, std::string how) {
    ParamSpec p = vector_param(std::move(name), std::move(doc)).derived(std::move(how));
    p.required = false;
    return p;
}

const DeclaredLight& point_light() {
    static const DeclaredLight type{
        {"light", "point", "a point lamp of uniform intensity (invisible to camera rays)",
         {light_position_param(), intensity_param()}},
        [](const ParamMap& p) -> std::shared_ptr<Light> {
            return std::make_shared<PointLight>(p.vector(light_position_param()), p.colour(intensity_param()));
        }};
    return type;
}

const std::vector<const DeclaredLight*>& light_types() {
    static const std::vector<const DeclaredLight*> types = {&point_light(), &spot_light(), &directional_light(), &projector_light()};
    return types;
}

}  // namespace fiiray
