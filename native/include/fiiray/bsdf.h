// The BSDF interface every material implements and every integrator uses.
//
// Directions are in the local shading frame (z = shading normal), both pointing away from the
// surface. eval() returns f * |cos(wi)|; sample() returns the weight f * |cos(wi)| / pdf.
#pragma once
#include <memory>
#include <optional>
#include "fiiray/texture.h"
#include "fiiray/vec.h"

namespace fiiray {

// Radiance: camera paths (wo toward the camera). Importance: light paths (wo toward the light),
// which differ for refraction (radiance scales by eta^2) and for shading normals.
enum class TransportMode { Radiance, Importance };

struct BSDFContext {
    TransportMode mode = TransportMode::Radiance;
    TextureEvalContext tex;  // where textured parameters are looked up
    // The surface's position derivatives along u and v in the local shading frame, for BSDFs
    // that need a tangent frame (needs_tangents()); zero otherwise. The frame is then (dp/du
    // orthogonalised, n x that, n); bitangent_sign is -1 where dp/dv lies on the other side
    // (mirrored uvs), as MikkTSpace signs its bitangent.
    Vec3 dpdu, dpdv;
    float bitangent_sign = 1;
};

struct BSDFSample {
    Vec3 wi;
    // f * |cos| / pdf. For a delta lobe: its reflectance or transmittance divided by the
    // probability of choosing it (glass reflection returns 1, not F).
    Spectrum weight;
    float pdf = 0;  // solid-angle density; for delta lobes the discrete probability of the lobe
    bool delta = false;
    float eta = 1;  // relative index of refraction crossed (1 unless refracted)
};

// Mirror reflection about the shading normal, in the local frame.
inline Vec3 reflect_local(const Vec3& w) { return {-w.x, -w.y, w.z}; }

inline float cos_theta(const Vec3& w) { return w.z; }
inline float abs_cos_theta(const Vec3& w) { return std::fabs(w.z); }
inline bool same_hemisphere(const Vec3& a, const Vec3& b) { return a.z * b.z > 0; }

class BSDF {
public:
    virtual ~BSDF() = default;
    virtual Spectrum eval(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const = 0;
    virtual float pdf(const BSDFContext& ctx, const Vec3& wo, const Vec3& wi) const = 0;
    // uc picks among lobes, u picks the direction within one.
    virtual std::optional<BSDFSample> sample(const BSDFContext& ctx, const Vec3& wo, float uc,
                                             Vec2 u) const = 0;
    // True when every lobe is a Dirac delta: eval() and pdf() are then always zero, and light
    // sampling is pointless at this vertex.
    virtual bool is_delta() const { return false; }
    // True when some lobe is a Dirac delta (MIS must treat sampled delta directions specially).
    virtual bool has_delta() const { return is_delta(); }
    // True when the BSDF needs the shading frame's s axis along dp/du and the position
    // derivatives (normal and bump maps, anisotropic lobes); other surfaces skip computing them.
    virtual bool needs_tangents() const { return false; }
};

using BSDFPtr = std::shared_ptr<const BSDF>;

}  // namespace fiiray
