// Smooth conductor (Mitsuba 3's conductor): a delta mirror weighted by the complex-IOR Fresnel
// reflectance at the angle of incidence, tinted. Reflects on either side, like the mirror.
#include "conductor_ior.h"
#include "fiiray/bsdfs.h"
#include "fresnel_conductor.h"

namespace fiiray {
namespace {

class Conductor final : public BSDF {
public:
    Conductor(SpectrumInput eta, SpectrumInput k, SpectrumInput tint)
        : eta_(std::move(eta)), k_(std::move(k)), tint_(std::move(tint)) {}
    Spectrum eval(const BSDFContext&, const Vec3&, const Vec3&) const override { return {}; }
    float pdf(const BSDFContext&, const Vec3&, const Vec3&) const override { return 0; }
    std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float, Vec2) const override {
        if (wo.z == 0) return std::nullopt;
        Spectrum f = fresnel_conductor(std::fabs(wo.z), eta_.eval(ctx.tex), k_.eval(ctx.tex));
        return BSDFSample{reflect_local(wo), f * tint_.eval(ctx.tex), 1.0f, true};
    }
    bool is_delta() const override { return true; }

private:
    SpectrumInput eta_, k_, tint_;
};

}  // namespace

BSDFPtr make_conductor(const SpectrumInput& eta, const SpectrumInput& k, const SpectrumInput& tint) {
    return std::make_shared<Conductor>(eta, k, tint);
}

const MaterialType& conductor_material() {
    static const ConductorSpecs& c = conductor_specs();
    static const MaterialType type{
        {"material", "conductor", "smooth metal: a mirror with the conductor Fresnel term (Mitsuba's conductor)",
         {c.material, c.eta, c.k, c.tint}},
        [](const ParamMap& p, const std::vector<Material>&) {
            ConductorIor ior = read_conductor_ior(p);
            return reflector(make_conductor(ior.eta, ior.k, p.colour_input(c.tint)));
        }};
    return type;
}

}  // namespace fiiray
