#include "fiiray/camera.h"
#include <stdexcept>

namespace fiiray {

CameraDesc make_camera_desc(const std::string& type, const ParamMap& p) {
    if (type != "pinhole" && type != "thinlens" && type != "orthographic")
        throw std::invalid_argument("unknown camera type '" + type + "'; use one of: pinhole, thinlens, orthographic");
    CameraDesc d;
    d.type = type;
    d.pos = p.color("pos", d.pos, -kInf, kInf);
    d.look_at = p.color("lookAt", d.look_at, -kInf, kInf);
    d.up = p.color("up", d.up, -kInf, kInf);
    d.fov_degrees = static_cast<float>(p.number("fov", d.fov_degrees, 1e-3, 179.0));
    d.focus_distance = static_cast<float>(p.number("focusDistance", -1, 1e-6, 1e30));
    d.fstop = static_cast<float>(p.number("fstop", d.fstop, 1e-3, 1e6));
    d.focal_length = static_cast<float>(p.number("focalLength", d.focal_length, 1e-9, 1e9));
    d.scale = static_cast<float>(p.number("scale", d.scale, 1e-30, 1e30));
    p.reject_unknown();
    Vec3 fwd = d.look_at - d.pos;
    if (!(length(fwd) > 0)) throw std::invalid_argument("camera: pos and lookAt coincide");
    if (!(length(cross(fwd, d.up)) > 0)) throw std::invalid_argument("camera: up is zero or parallel to the view direction");
    return d;
}

CameraBasis::CameraBasis(const CameraDesc& d, int width, int height, float margin_pixels)
    : pos(d.pos), margin{margin_pixels / static_cast<float>(width), margin_pixels / static_cast<float>(height)} {
    forward = normalize(d.look_at - d.pos);
    right = normalize(cross(forward, d.up));
    up = cross(right, forward);
    aspect = static_cast<float>(width) / static_cast<float>(height);
}

std::unique_ptr<Camera> make_camera(const CameraDesc& d, int width, int height, float margin_pixels) {
    if (d.type == "thinlens") return make_thin_lens_camera(d, width, height, margin_pixels);
    if (d.type == "orthographic") return make_orthographic_camera(d, width, height, margin_pixels);
    return make_pinhole_camera(d, width, height, margin_pixels);
}

}  // namespace fiiray
