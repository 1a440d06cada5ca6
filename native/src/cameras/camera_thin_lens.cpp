// Thin-lens camera: depth of field from a lens of radius focal_length / (2 f-stop), focused on
// the plane at focus_distance in front of the camera.
#include <cmath>
#include "fiiray/camera.h"
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

class ThinLens final : public Camera {
public:
    ThinLens(const CameraDesc& d, int w, int h, float margin)
        : b_(d, w, h, margin),
          tan_half_(std::tan(d.fov_degrees * kPi / 360)),
          lens_radius_(d.focal_length / (2 * d.fstop)),
          focus_(d.focus_distance.value_or(length(d.look_at - d.pos))) {}
    // The lens blur is left out: textures are filtered as for the pinhole at the lens centre.
    RayCone pixel_cone() const override { return {0, b_.pixel * tan_half_}; }
    Ray generate_ray(Vec2 ndc, Vec2 lens) const override {
        Vec2 s = b_.screen(ndc) * tan_half_;
        // Point on the plane of focus seen through this pixel by the lens centre.
        Vec3 focus_point = b_.pos + (b_.forward + b_.right * s.x + b_.up * s.y) * focus_;
        Vec2 l = sample_concentric_disk(lens) * lens_radius_;
        Vec3 origin = b_.pos + b_.right * l.x + b_.up * l.y;
        return {origin, normalize(focus_point - origin), kInf};
    }

    std::optional<CameraConnection> connect(const Vec3& p, Vec2 u_lens) const override {
        Vec2 l = sample_concentric_disk(u_lens) * lens_radius_;
        Vec3 p_lens = b_.pos + b_.right * l.x + b_.up * l.y;
        Vec3 d = p - p_lens;
        float dist = length(d);
        float cos_theta = dot(d, b_.forward) / dist;
        if (!(cos_theta > 0)) return std::nullopt;
        // The ray from the lens point through p meets the plane of focus where the pixel's
        // pinhole ray would: that point names the pixel.
        Vec3 focus_point = p_lens + d * (focus_ / dot(d, b_.forward));
        Vec3 rel = (focus_point - b_.pos) / focus_;
        std::optional<Vec2> ndc = b_.ndc({dot(rel, b_.right) / tan_half_, dot(rel, b_.up) / tan_half_});
        if (!ndc) return std::nullopt;
        // We = 1 / (A_film A_lens cos^4), pdf = dist^2 / (cos A_lens).
        float area = 4 * tan_half_ * tan_half_ * b_.aspect;
        float c3 = cos_theta * cos_theta * cos_theta;
        return CameraConnection{p_lens, -d / dist, dist, Spectrum(1 / (area * c3 * dist * dist)), *ndc};
    }

    float pdf_point(const Vec3& p_lens, const Vec3& p, const Vec3& n) const override {
        Vec3 d = p - p_lens;
        float dist2 = length_squared(d);
        float cos_theta = dot(d, b_.forward) / std::sqrt(dist2);
        if (!(cos_theta > 0)) return 0;
        Vec3 rel = (p_lens + d * (focus_ / dot(d, b_.forward)) - b_.pos) / focus_;
        if (!b_.ndc({dot(rel, b_.right) / tan_half_, dot(rel, b_.up) / tan_half_})) return 0;
        // From a given lens point, directions are uniform over the plane of focus, which is the
        // film scaled by the focus distance: the same 1 / (A cos^3) as a pinhole.
        float area = 4 * tan_half_ * tan_half_ * b_.aspect;
        float pdf_dir = 1 / (area * cos_theta * cos_theta * cos_theta);
        return pdf_dir * std::fabs(dot(n, d)) / (dist2 * std::sqrt(dist2));
    }

private:
    CameraBasis b_;
    float tan_half_, lens_radius_, focus_;
};

}  // namespace

std::unique_ptr<Camera> make_thin_lens_camera(const CameraDesc& d, int w, int h, float margin) {
    return std::make_unique<ThinLens>(d, w, h, margin);
}

const CameraType& thin_lens_camera() {
    static const ParamSpec focus_distance =
        number_param("focusDistance", 0, 1e-6, 1e30, "distance to the plane in focus").derived("|lookAt − pos|");
    static const ParamSpec fstop =
        number_param("fstop", 2.8, 1e-3, 1e6, "f-number: the aperture's diameter is `focalLength` / `fstop`");
    static const ParamSpec focal_length =
        number_param("focalLength", 0.05, 1e-9, 1e9, "focal length of the lens, scene units (0.05: 50 mm in metres)");
    static const CameraType type{
        {"camera", "thinlens", "a thin lens: depth of field around the plane in focus",
         with_placement({field_of_view_param(), focus_distance, fstop, focal_length})},
        [](const ParamMap& p) {
            CameraDesc d = placed_camera(p);
            d.fov_degrees = static_cast<float>(p.number(field_of_view_param()));
            if (std::optional<double> f = p.number_if_given(focus_distance)) d.focus_distance = static_cast<float>(*f);
            d.fstop = static_cast<float>(p.number(fstop));
            d.focal_length = static_cast<float>(p.number(focal_length));
            return d;
        }};
    return type;
}

}  // namespace fiiray
