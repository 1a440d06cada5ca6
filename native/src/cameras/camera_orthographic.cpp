// Orthographic camera: parallel rays over a view of half-height `scale`.
#include "fiiray/camera.h"

namespace fiiray {
namespace {

class Orthographic final : public Camera {
public:
    Orthographic(const CameraDesc& d, int w, int h, float margin) : b_(d, w, h, margin), scale_(d.scale) {}
    RayCone pixel_cone() const override { return {b_.pixel * scale_, 0}; }
    Ray generate_ray(Vec2 ndc, Vec2) const override {
        Vec2 s = b_.screen(ndc) * scale_;
        return {b_.pos + b_.right * s.x + b_.up * s.y, b_.forward, kInf};
    }

    std::optional<CameraConnection> connect(const Vec3& p, Vec2) const override {
        Vec3 d = p - b_.pos;
        float depth = dot(d, b_.forward);
        if (!(depth > 0)) return std::nullopt;
        std::optional<Vec2> ndc = b_.ndc({dot(d, b_.right) / scale_, dot(d, b_.up) / scale_});
        if (!ndc) return std::nullopt;
        // Parallel rays: a delta in direction, so the importance is 1 / film area, with no
        // distance falloff.
        float area = 4 * scale_ * scale_ * b_.aspect;
        Vec3 p_film = p - b_.forward * depth;
        return CameraConnection{p_film, -b_.forward, depth, Spectrum(1 / area), *ndc};
    }

    float pdf_point(const Vec3&, const Vec3& p, const Vec3& n) const override {
        Vec3 d = p - b_.pos;
        if (!(dot(d, b_.forward) > 0)) return 0;
        if (!b_.ndc({dot(d, b_.right) / scale_, dot(d, b_.up) / scale_})) return 0;
        // Ray origins are uniform over the film; a surface tilted away from the view direction
        // receives them spread over a larger area.
        float area = 4 * scale_ * scale_ * b_.aspect;
        return std::fabs(dot(n, b_.forward)) / area;
    }

private:
    CameraBasis b_;
    float scale_;
};

}  // namespace

std::unique_ptr<Camera> make_orthographic_camera(const CameraDesc& d, int w, int h, float margin) {
    return std::make_unique<Orthographic>(d, w, h, margin);
}

const CameraType& orthographic_camera() {
    static const ParamSpec scale = number_param("scale", 1.0, 1e-30, 1e30, "half the image height, scene units");
    static const CameraType type{
        {"camera", "orthographic", "parallel rays: no perspective", with_placement({scale})},
        [](const ParamMap& p) {
            CameraDesc d = placed_camera(p);
            d.scale = static_cast<float>(p.number(scale));
            return d;
        }};
    return type;
}

}  // namespace fiiray
