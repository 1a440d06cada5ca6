// Pinhole camera with a vertical field of view.
#include <cmath>
#include "fiiray/camera.h"

namespace fiiray {
namespace {

class Pinhole final : public Camera {
public:
    Pinhole(const CameraDesc& d, int w, int h) : b_(d, w, h), tan_half_(std::tan(d.fov_degrees * kPi / 360)) {}
    Ray generate_ray(Vec2 ndc, Vec2) const override {
        Vec2 s = b_.screen(ndc) * tan_half_;
        return {b_.pos, normalize(b_.forward + b_.right * s.x + b_.up * s.y), kInf};
    }

private:
    CameraBasis b_;
    float tan_half_;
};

}  // namespace

std::unique_ptr<Camera> make_pinhole_camera(const CameraDesc& d, int w, int h) {
    return std::make_unique<Pinhole>(d, w, h);
}

}  // namespace fiiray
