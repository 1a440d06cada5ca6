// Pinhole camera with a vertical field of view.
#include <cmath>
#include "fiiray/camera.h"

namespace fiiray {
namespace {

class Pinhole final : public Camera {
public:
    Pinhole(const CameraDesc& d, int w, int h, float margin) : b_(d, w, h, margin), tan_half_(std::tan(d.fov_degrees * kPi / 360)) {}
    RayCone pixel_cone() const override { return {0, b_.pixel * tan_half_}; }
    Ray generate_ray(Vec2 ndc, Vec2) const override {
        Vec2 s = b_.screen(ndc) * tan_half_;
        return {b_.pos, normalize(b_.forward + b_.right * s.x + b_.up * s.y), kInf};
    }

    std::optional<CameraConnection> connect(const Vec3& p, Vec2) const override {
        Vec3 d = p - b_.pos;
        float dist = length(d);
        float cos_theta = dot(d, b_.forward) / dist;
        if (!(cos_theta > 0)) return std::nullopt;
        Vec3 on_plane = d / dot(d, b_.forward);  // the image plane at distance 1
        std::optional<Vec2> ndc = b_.ndc({dot(on_plane, b_.right) / tan_half_, dot(on_plane, b_.up) / tan_half_});
        if (!ndc) return std::nullopt;
        // We = 1 / (A cos^4), pdf = dist^2 / cos (a point lens): We / pdf = 1 / (A cos^3 dist^2).
        float area = 4 * tan_half_ * tan_half_ * b_.aspect;
        float c3 = cos_theta * cos_theta * cos_theta;
        return CameraConnection{b_.pos, -d / dist, dist, Spectrum(1 / (area * c3 * dist * dist)), *ndc};
    }

    float pdf_point(const Vec3&, const Vec3& p, const Vec3& n) const override {
        Vec3 d = p - b_.pos;
        float dist2 = length_squared(d);
        float cos_theta = dot(d, b_.forward) / std::sqrt(dist2);
        if (!(cos_theta > 0)) return 0;
        Vec3 on_plane = d / dot(d, b_.forward);
        if (!b_.ndc({dot(on_plane, b_.right) / tan_half_, dot(on_plane, b_.up) / tan_half_})) return 0;
        // Directions are uniform over the image plane at distance 1: pdf = 1 / (A cos^3).
        float area = 4 * tan_half_ * tan_half_ * b_.aspect;
        float pdf_dir = 1 / (area * cos_theta * cos_theta * cos_theta);
        return pdf_dir * std::fabs(dot(n, d)) / (dist2 * std::sqrt(dist2));
    }

private:
    CameraBasis b_;
    float tan_half_;
};

}  // namespace

std::unique_ptr<Camera> make_pinhole_camera(const CameraDesc& d, int w, int h, float margin) {
    return std::make_unique<Pinhole>(d, w, h, margin);
}

const ParamSpec& field_of_view_param() {
    static const ParamSpec fov =
        number_param("fov", 45.0, 1e-3, 179.0, "vertical field of view, degrees").in_xml_as("angle");
    return fov;
}

const CameraType& pinhole_camera() {
    static const CameraType type{
        {"camera", "pinhole", "a point lens: everything in focus", with_placement({field_of_view_param()})},
        [](const ParamMap& p) {
            CameraDesc d = placed_camera(p);
            d.fov_degrees = static_cast<float>(p.number(field_of_view_param()));
            return d;
        }};
    return type;
}

}  // namespace fiiray
