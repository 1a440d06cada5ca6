// The Light interface, shaped like pbrt-v4's and Mitsuba 3's: every light (emissive meshes,
// point and spot lamps, directional suns, environments) answers the same questions, and the
// integrators reach lights only through it and through the LightSampler that picks one.
//
// Densities: sample_li's pdf is per unit solid angle at the shading point (1 for delta lights:
// the sample is certain given the light). sample_le's pdf_pos is per unit area of the emitting
// point (per unit area of the disk light paths start on for infinite lights; 1 for a delta
// position) and pdf_dir per unit solid angle (1 for a delta direction). None include the
// probability of choosing the light; the LightSampler gives that.
#pragma once
#include <optional>
#include "fiiray/light_bounds.h"
#include "fiiray/ray.h"
#include "fiiray/vec.h"

namespace fiiray {

enum class LightType {
    DeltaPosition,   // a point: point and spot lamps
    DeltaDirection,  // one direction: a directional light without angular size
    Area,            // a surface: emissive meshes
    Infinite,        // arrives from infinitely far: environments, a sun with angular size
};

inline bool is_delta(LightType t) { return t == LightType::DeltaPosition || t == LightType::DeltaDirection; }
// Lights whose emission comes from infinitely far and whose light paths start on a disk.
inline bool is_at_infinity(LightType t) { return t == LightType::DeltaDirection || t == LightType::Infinite; }

// The point that light is sampled for: its position, error bound and geometric normal (zero
// when there is no surface), so the shadow ray can leave it robustly. A light may sample
// differently for a point with a normal; with a zero normal its sample_li density must be the
// direction density of its own light paths (sample_le), which bidirectional MIS relies on.
struct LightSampleContext {
    Vec3 p, p_error, n;
};

struct LightLiSample {
    Spectrum radiance;  // arriving at the shading point along -wi (before the pdf)
    Vec3 wi;            // unit, from the shading point toward the light
    float pdf = 0;      // solid angle at the shading point; 1 for delta lights
    Vec3 p, n, p_error;  // the light point (n zero where the light has no surface)
    bool at_infinity = false;  // the shadow ray is unbounded
};

struct LightLeSample {
    Ray ray;            // unit direction; its origin is offset from the surface the ray leaves
    Vec3 p;             // the emitting point itself
    Vec3 n;             // surface normal on the side the ray leaves; zero where there is no surface
    Vec3 p_error;
    Spectrum radiance;  // carried along the ray (radiance, or intensity for delta positions)
    float pdf_pos = 0, pdf_dir = 0;
};

// The random numbers a light sample uses: `pick` chooses among a light's parts (a mesh light's
// triangles) with double resolution, `u` places the point or direction.
struct LightU {
    double pick;
    Vec2 u;
};

class Light {
public:
    explicit Light(LightType type) : type_(type) {}
    virtual ~Light() = default;
    LightType type() const { return type_; }
    // The scene format's name for the kind of light ("area", "point", "image", ...).
    virtual const char* name() const = 0;

    // Called once the scene's bounds are known (lights at infinity size their disk by them).
    virtual void preprocess(const Vec3& scene_center, float scene_radius) {}

    virtual std::optional<LightLiSample> sample_li(const LightSampleContext& ctx, const LightU& u) const = 0;
    // Solid-angle density of sample_li choosing direction wi; for area lights `p_light`/`n_light`
    // are where the ray along wi meets the light. Zero for delta lights.
    virtual float pdf_li(const LightSampleContext& ctx, const Vec3& wi, const Vec3& p_light, const Vec3& n_light) const = 0;

    // Area lights: radiance leaving their surface at p, of normal n, toward unit w.
    virtual Spectrum radiance(const Vec3& p, const Vec3& n, const Vec3& w) const { return {}; }
    // Lights at infinity: radiance arriving along a ray that escapes the scene in unit direction d.
    virtual Spectrum le(const Vec3& d) const { return {}; }

    virtual std::optional<LightLeSample> sample_le(const LightU& u_pos, Vec2 u_dir, float u_side) const = 0;
    // Densities of sample_le producing a ray from (p, n) in unit direction d (for lights at
    // infinity d is the travel direction and p is ignored).
    virtual void pdf_le(const Vec3& p, const Vec3& n, const Vec3& d, float& pdf_pos, float& pdf_dir) const = 0;

    // Emitted power (luminance, watts up to a constant), for choosing lights in proportion to it.
    virtual float power() const = 0;
    // Where the light is and emits, for the light BVH; nothing for lights at infinity.
    virtual std::optional<LightBounds> bounds() const { return std::nullopt; }
    virtual size_t memory_bytes() const { return 0; }

private:
    LightType type_;
};

}  // namespace fiiray
