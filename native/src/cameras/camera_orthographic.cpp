// Orthographic camera: parallel rays over a view of half-height `scale`.
#include "fiiray/camera.h"

namespace fiiray {
namespace {

class Orthographic final : public Camera {
public:
    Orthographic(const CameraDesc& d, int w, int h) : b_(d, w, h), scale_(d.scale) {}
    Ray generate_ray(Vec2 ndc, Vec2) const override {
        Vec2 s = b_.screen(ndc) * scale_;
        return {b_.pos + b_.right * s.x + b_.up * s.y, b_.forward, kInf};
    }

private:
    CameraBasis b_;
    float scale_;
};

}  // namespace

std::unique_ptr<Camera> make_orthographic_camera(const CameraDesc& d, int w, int h) {
    return std::make_unique<Orthographic>(d, w, h);
}

}  // namespace fiiray
