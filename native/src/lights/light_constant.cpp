// A uniform environment: the same radiance from every direction.
#include "fiiray/light_at_infinity.h"
#include "fiiray/lights.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class ConstantEnvironment final : public LightAtInfinity {
public:
    explicit ConstantEnvironment(Spectrum radiance) : LightAtInfinity(LightType::Infinite), radiance_(radiance) {}

    const char* name() const override { return "constant"; }


    // From a surface, directions are cosine-distributed about its normal, as a diffuse BSDF
    // samples them, so the two strategies agree where both apply; from no surface (and in
    // bidirectional MIS, which needs one density for every point) they are uniform.
    std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU& u) const override {
        LightLiSample s;
        if (is_black(ctx.n)) {
            s.wi = sample_uniform_sphere(u.u);
            s.pdf = uniform_sphere_pdf();
        } else {
            Vec3 local = sample_cosine_hemisphere(u.u);
            if (!(local.z > 0)) return std::nullopt;
            s.wi = Frame(ctx.n).to_world(local);
            s.pdf = cosine_hemisphere_pdf(local.z);
        }
        s.radiance = radiance_;
        s.p = far_point(s.wi);
        s.at_infinity = true;
        return s;
    }

    float pdf_li(const LightSampleContext& ctx, const Vec3& wi, const Vec3&, const Vec3&) const override {
        return is_black(ctx.n) ? uniform_sphere_pdf() : cosine_hemisphere_pdf(dot(ctx.n, wi));
    }

    Spectrum le(const Vec3&) const override { return radiance_; }

    std::optional<LightLeSample> sample_le(const LightU& u_pos, Vec2 u_dir, float) const override {
        LightLeSample s;
        Vec3 wi = sample_uniform_sphere(u_dir);
        s.ray = disk_ray(wi, u_pos.u);
        s.p = s.ray.o;
        s.radiance = radiance_;
        s.pdf_pos = disk_pdf();
        s.pdf_dir = uniform_sphere_pdf();
        return s;
    }

    void pdf_le(const Vec3&, const Vec3&, const Vec3&, float& pdf_pos, float& pdf_dir) const override {
        pdf_pos = disk_pdf();
        pdf_dir = uniform_sphere_pdf();
    }

    float power() const override { return 4 * kPi * kPi * scene_radius() * scene_radius() * luminance(radiance_); }

private:
    Spectrum radiance_;
};

}  // namespace

std::shared_ptr<Light> make_constant_environment(Spectrum radiance) {
    return std::make_shared<ConstantEnvironment>(radiance);
}

}  // namespace fiiray
