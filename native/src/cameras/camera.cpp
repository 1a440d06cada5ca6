#include "fiiray/camera.h"
#include <stdexcept>

namespace fiiray {

namespace {

const ParamSpec& pos_param() {
    static const ParamSpec p = vector_param("pos", "eye position");
    return p;
}
const ParamSpec& look_at_param() {
    static const ParamSpec p = vector_param("lookAt", "a point the camera looks at");
    return p;
}
const ParamSpec& up_param() {
    static const ParamSpec p =
        vector_param("up", "which way is up in the image; not parallel to `lookAt − pos`");
    return p;
}

const ParamSpec& shift_x_param() {
    static const ParamSpec p = number_param(
        "shiftX", 0.0, -100, 100, "lens shift: moves the image window right by this many image heights");
    return p;
}
const ParamSpec& shift_y_param() {
    static const ParamSpec p = number_param(
        "shiftY", 0.0, -100, 100, "lens shift: moves the image window up by this many image heights");
    return p;
}

}  // namespace

std::vector<ParamSpec> with_placement(std::vector<ParamSpec> own) {
    std::vector<ParamSpec> params = {pos_param(), look_at_param(), up_param()};
    params.insert(params.end(), own.begin(), own.end());
    params.push_back(shift_x_param());
    params.push_back(shift_y_param());
    return params;
}

CameraDesc placed_camera(const ParamMap& p) {
    CameraDesc d;
    d.pos = p.vector(pos_param());
    d.look_at = p.vector(look_at_param());
    d.up = p.vector(up_param());
    d.shift = {static_cast<float>(p.number(shift_x_param())), static_cast<float>(p.number(shift_y_param()))};
    return d;
}

const std::vector<const CameraType*>& camera_types() {
    static const std::vector<const CameraType*> types = {&pinhole_camera(), &thin_lens_camera(),
                                                         &orthographic_camera()};
    return types;
}

CameraDesc make_camera_desc(const std::string& type, const ParamMap& p) {
    const CameraType& t = find_type(camera_types(), "camera", type);
    p.reject_unknown(t.schema);
    CameraDesc d = t.make(p);
    d.type = type;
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
    pixel = 2.0f / static_cast<float>(height);
    shift = d.shift * 2.0f;
}

std::unique_ptr<Camera> make_camera(const CameraDesc& d, int width, int height, float margin_pixels) {
    if (d.type == "thinlens") return make_thin_lens_camera(d, width, height, margin_pixels);
    if (d.type == "orthographic") return make_orthographic_camera(d, width, height, margin_pixels);
    return make_pinhole_camera(d, width, height, margin_pixels);
}

}  // namespace fiiray
