// Thin-lens camera: depth of field from a lens of radius focal_length / (2 f-stop), focused on
// the plane at focus_distance in front of the camera.
#include <cmath>
#include "fiiray/camera.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class ThinLens final : public Camera {
public:
    ThinLens(const CameraDesc& d, int w, int h)
        : b_(d, w, h),
          tan_half_(std::tan(d.fov_degrees * kPi / 360)),
          lens_radius_(d.focal_length / (2 * d.fstop)),
          focus_(d.focus_distance > 0 ? d.focus_distance : length(d.look_at - d.pos)) {}
    Ray generate_ray(Vec2 ndc, Vec2 lens) const override {
        Vec2 s = b_.screen(ndc) * tan_half_;
        // Point on the plane of focus seen through this pixel by the lens centre.
        Vec3 focus_point = b_.pos + (b_.forward + b_.right * s.x + b_.up * s.y) * focus_;
        Vec2 l = sample_concentric_disk(lens) * lens_radius_;
        Vec3 origin = b_.pos + b_.right * l.x + b_.up * l.y;
        return {origin, normalize(focus_point - origin), kInf};
    }

private:
    CameraBasis b_;
    float tan_half_, lens_radius_, focus_;
};

}  // namespace

std::unique_ptr<Camera> make_thin_lens_camera(const CameraDesc& d, int w, int h) {
    return std::make_unique<ThinLens>(d, w, h);
}

}  // namespace fiiray
