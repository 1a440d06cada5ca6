// Lambertian diffuse reflection, f = rho / pi, cosine-weighted sampling.
#include "fiiray/bsdfs.h"
#include "fiiray/material_types.h"
#include "fiiray/sampling.h"
#include "two_sided.h"

namespace fiiray {
namespace {

class Lambert final : public BSDF {
public:
    explicit Lambert(SpectrumInput r) : r_(std::move(r)) {}
    Spectrum eval(const BSDFContext& ctx, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        if (wi.z <= 0 || wo.z <= 0) return {};
        return r_.eval(ctx.tex) * (kInvPi * wi.z);
    }
    float pdf(const BSDFContext&, const Vec3& wo_in, const Vec3& wi_in) const override {
        Vec3 wo = wo_in, wi = wi_in;
        flip_to_upper(wo, wi);
        return wo.z > 0 ? cosine_hemisphere_pdf(wi.z) : 0;
    }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float, Vec2 u) const override {
        if (wo.z == 0) return std::nullopt;
        Vec3 wi = sample_cosine_hemisphere(u);
        if (wi.z <= 0) return std::nullopt;
        float pdf = cosine_hemisphere_pdf(wi.z);
        if (wo.z < 0) wi.z = -wi.z;
        return BSDFSample{wi, r_.eval(ctx.tex), pdf, false};
    }

private:
    SpectrumInput r_;
};

class Black final : public BSDF {
public:
    Spectrum eval(const BSDFContext&, const Vec3&, const Vec3&) const override { return {}; }
    float pdf(const BSDFContext&, const Vec3&, const Vec3&) const override { return 0; }
    std::optional<BSDFSample> sample(const BSDFContext&, const Vec3&, float, Vec2) const override {
        return std::nullopt;
    }
};

}  // namespace

BSDFPtr make_lambert(const SpectrumInput& reflectance) { return std::make_shared<Lambert>(reflectance); }
BSDFPtr make_black() { return std::make_shared<Black>(); }

const MaterialType& diffuse_material() {
    static const ParamSpec color = reflectance_param("color", 0.8f, "reflectance").textured();
    static const MaterialType type{{"material", "diffuse", "Lambertian reflector", {color}},
                                   [](const ParamMap& p, const std::vector<Material>&) {
                                       return reflector(make_lambert(p.colour_input(color)));
                                   }};
    return type;
}

}  // namespace fiiray
