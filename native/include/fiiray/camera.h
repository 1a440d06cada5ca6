// Cameras map a film position and a lens sample to a primary ray.
#pragma once
#include <memory>
#include <optional>
#include <string>
#include <vector>
#include "fiiray/param_schema.h"
#include "fiiray/params.h"
#include "fiiray/ray.h"

namespace fiiray {

// What the scene says about the camera; the camera itself is made for a resolution. The values
// come from the camera type's declared parameters (camera_*.cpp), which hold the defaults.
struct CameraDesc {
    std::string type;
    Vec3 pos, look_at, up;
    float fov_degrees = 0;                // vertical; perspective cameras
    std::optional<float> focus_distance;  // thin lens; none: the distance from pos to look_at
    float fstop = 0;                      // thin lens
    float focal_length = 0;               // thin lens, scene units
    float scale = 0;                      // orthographic half-height
    Vec2 shift;                           // lens shift, in image heights (every camera)
};

// A camera type: reads a CameraDesc through its declared parameters.
using CameraType = DeclaredType<CameraDesc (*)(const ParamMap& params)>;
const CameraType& pinhole_camera();       // camera_pinhole.cpp
const CameraType& thin_lens_camera();     // camera_thin_lens.cpp
const CameraType& orthographic_camera();  // camera_orthographic.cpp
// Every camera type, in the order the docs list them.
const std::vector<const CameraType*>& camera_types();

// Every camera type's parameters begin with where it stands and looks (pos, lookAt, up):
// `own` after them, and the reading of them into a CameraDesc.
std::vector<ParamSpec> with_placement(std::vector<ParamSpec> own);
CameraDesc placed_camera(const ParamMap& params);
// The perspective cameras' vertical field of view (camera_pinhole.cpp).
const ParamSpec& field_of_view_param();

// Validates and reads camera parameters, by their native names (fov where files write angle).
CameraDesc make_camera_desc(const std::string& type, const ParamMap& params);

struct CameraBasis {
    Vec3 pos, forward, right, up;  // right-handed, unit length
    float aspect;                  // width / height
    float pixel;                   // a pixel's height on the image plane (screen units)
    Vec2 margin;                   // how far connections may land outside the film, in ndc
    Vec2 shift;                    // the lens shift, in screen units (2 per image height)
    // margin_pixels: a pixel filter wider than a pixel gathers camera samples from beyond the
    // film's edge, so connections (splats) must reach that far too.
    CameraBasis(const CameraDesc& d, int width, int height, float margin_pixels = 0);
    // ndc in [0,1]^2 with (0,0) the top-left corner of the image; returns the image-plane offset.
    Vec2 screen(Vec2 ndc) const { return {(2 * ndc.x - 1) * aspect + shift.x, 1 - 2 * ndc.y + shift.y}; }
    // The inverse of screen(); nothing outside the film and its margin.
    std::optional<Vec2> ndc(Vec2 screen_pos) const {
        Vec2 n{((screen_pos.x - shift.x) / aspect + 1) * 0.5f, (1 - (screen_pos.y - shift.y)) * 0.5f};
        if (!(n.x >= -margin.x && n.x < 1 + margin.x && n.y >= -margin.y && n.y < 1 + margin.y)) return std::nullopt;
        return n;
    }
};

// A connection from a scene point to the camera, for light tracing and bidirectional methods.
struct CameraConnection {
    Vec3 p_lens;         // point on the lens (the camera position for a pinhole)
    Vec3 wi;             // unit direction from the scene point toward p_lens
    float dist = 0;      // distance to p_lens (infinite for orthographic)
    Spectrum importance; // We / pdf, with pdf the solid-angle (or delta) density of wi
    Vec2 ndc;            // where the connection lands on the film
};

// The footprint of a pixel's rays, as a cone: `width` at the camera, growing by `spread` per unit
// of distance (Akenine-Möller et al. 2021's ray cones), for texture filtering.
struct RayCone {
    float width = 0, spread = 0;
};

class Camera {
public:
    virtual ~Camera() = default;
    virtual RayCone pixel_cone() const = 0;
    virtual Ray generate_ray(Vec2 ndc, Vec2 lens) const = 0;
    // Samples a point on the lens as seen from `p` and returns the connection, or nothing when
    // `p` projects outside the film or lies behind the camera. The importance is normalised so
    // that splatting it for every light path, and dividing the film by the samples per pixel,
    // gives the same pixel values as the camera's own rays (pbrt-v4's convention).
    virtual std::optional<CameraConnection> connect(const Vec3& p, Vec2 u_lens) const = 0;
    // Area density, at the surface point p with geometric normal n, of the camera's own rays from
    // the lens point p_lens reaching p (zero outside the film): what bidirectional methods weigh
    // a light path's connection to the camera against.
    virtual float pdf_point(const Vec3& p_lens, const Vec3& p, const Vec3& n) const = 0;
};

std::unique_ptr<Camera> make_pinhole_camera(const CameraDesc& d, int width, int height, float margin_pixels);
std::unique_ptr<Camera> make_thin_lens_camera(const CameraDesc& d, int width, int height, float margin_pixels);
std::unique_ptr<Camera> make_orthographic_camera(const CameraDesc& d, int width, int height, float margin_pixels);
std::unique_ptr<Camera> make_camera(const CameraDesc& d, int width, int height, float margin_pixels = 0);

}  // namespace fiiray
