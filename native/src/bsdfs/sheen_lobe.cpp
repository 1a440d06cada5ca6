#include "sheen_lobe.h"
#include <cmath>
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

float clamp_roughness(float r) { return std::clamp(r, SheenLobe::kMinRoughness, 1.0f); }

}  // namespace

float SheenLobe::unscaled(float r, const Vec3& wo, const Vec3& wi) {
    if (!(wo.z > 0 && wi.z > 0)) return 0;
    Vec3 h = wo + wi;
    float len2 = length_squared(h);
    if (!(len2 > 0)) return 0;
    float sin2_h = std::max(0.0f, 1 - h.z * h.z / len2);
    float d = (2 + 1 / r) * std::pow(sin2_h, 0.5f / r) / (2 * kPi);
    return d * wi.z / (4 * (wi.z + wo.z - wi.z * wo.z));
}

// E(r, mu) by the midpoint rule over the hemisphere (uniform in cos_i, and phi in [0, pi]:
// the lobe is symmetric about the plane of wo), and the peak over mu of each roughness node.
struct SheenLobe::Table {
    static constexpr int kN = 48;
    AlbedoGrid raw{[](float roughness, float mu) {
        float r = clamp_roughness(roughness);
        Vec3 wo(std::sqrt(1 - mu * mu), 0, mu);
        double sum = 0;
        for (int a = 0; a < kN; ++a) {
            float c = (a + 0.5f) / kN, s = std::sqrt(1 - c * c);
            for (int b = 0; b < kN; ++b) {
                float phi = kPi * (b + 0.5f) / kN;
                sum += unscaled(r, wo, Vec3(s * std::cos(phi), s * std::sin(phi), c));
            }
        }
        return float(sum * 2 * kPi / (kN * kN));
    }};
    std::vector<float> peak;
    Table() : peak(AlbedoGrid::kRough) {
        for (int i = 0; i < AlbedoGrid::kRough; ++i) peak[i] = raw.max_at_node(i);
    }
};

const SheenLobe::Table& SheenLobe::table() {
    static const Table t;
    return t;
}

// 1 / max(1, peak): the peak interpolated linearly between roughness nodes lies above the true
// one (it is convex in the node coordinate), and a margin covers the quadrature's error.
float SheenLobe::scale(float roughness) {
    const Table& t = table();
    auto [i, f] = AlbedoGrid::roughness_cell(clamp_roughness(roughness));
    float peak = t.peak[i] + f * (t.peak[i + 1] - t.peak[i]);
    return 1 / std::max(1.0f, 1.005f * peak);
}

float SheenLobe::value(float roughness, const Vec3& wo, const Vec3& wi) {
    return scale(roughness) * unscaled(clamp_roughness(roughness), wo, wi);
}

float SheenLobe::albedo(float roughness, float mu) {
    float r = clamp_roughness(roughness);
    return std::min(1.0f, scale(r) * table().raw(r, mu));
}

}  // namespace fiiray
