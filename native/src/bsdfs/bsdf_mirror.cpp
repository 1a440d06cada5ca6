// Perfect specular reflection, tinted.
#include "fiiray/bsdfs.h"

namespace fiiray {
namespace {

class Mirror final : public BSDF {
public:
    explicit Mirror(const Spectrum& tint) : tint_(tint) {}
    Spectrum eval(const BSDFContext&, const Vec3&, const Vec3&) const override { return {}; }
    float pdf(const BSDFContext&, const Vec3&, const Vec3&) const override { return 0; }
    std::optional<BSDFSample> sample(const BSDFContext&, const Vec3& wo, float, Vec2) const override {
        if (wo.z == 0) return std::nullopt;
        return BSDFSample{reflect_local(wo), tint_, 1.0f, true};
    }
    bool is_delta() const override { return true; }

private:
    Spectrum tint_;
};

}  // namespace

BSDFPtr make_mirror(const Spectrum& tint) { return std::make_shared<Mirror>(tint); }

}  // namespace fiiray
