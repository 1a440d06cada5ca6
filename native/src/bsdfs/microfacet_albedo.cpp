#include "microfacet_albedo.h"
#include <algorithm>
#include <array>
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

constexpr int kMu = 32, kAlpha = 32;  // mu at cell centres (j + 1/2) / kMu; alpha at i / (kAlpha - 1)
constexpr int kStrata = 20;           // per axis of the visible-normal quadrature

struct AlbedoTable {
    std::array<float, kMu * kAlpha> e;
    std::array<float, kAlpha> e_avg;

    explicit AlbedoTable(MicrofacetType type) {
        for (int i = 0; i < kAlpha; ++i) {
            float alpha = float(i) / (kAlpha - 1);
            Microfacet mf(type, alpha, alpha);
            double avg = 0;
            for (int j = 0; j < kMu; ++j) {
                float mu = (j + 0.5f) / kMu;
                Vec3 wo(std::sqrt(1 - mu * mu), 0, mu);
                // E = expected G2 / G1(wo) over the visible normals, wi the mirror direction.
                double sum = 0;
                float g1 = mf.G1(wo);
                for (int a = 0; a < kStrata; ++a)
                    for (int b = 0; b < kStrata; ++b) {
                        Vec2 u((a + 0.5f) / kStrata, (b + 0.5f) / kStrata);
                        Vec3 wi = reflect(wo, mf.sample_visible(wo, u));
                        if (wi.z > 0) sum += mf.G2(wo, wi) / g1;
                    }
                float albedo = float(sum / (kStrata * kStrata));
                e[i * kMu + j] = albedo;
                avg += 2.0 * albedo * mu / kMu;
            }
            e_avg[i] = float(avg);
        }
    }
};

const AlbedoTable& table(MicrofacetType type) {
    if (type == MicrofacetType::GGX) {
        static const AlbedoTable ggx(MicrofacetType::GGX);
        return ggx;
    }
    static const AlbedoTable beckmann(MicrofacetType::Beckmann);
    return beckmann;
}

// Cell and weight of a coordinate on a grid of n nodes, clamped at the ends.
std::pair<int, float> grid(float x, int n) {
    x = std::clamp(x, 0.0f, float(n - 1));
    int i = std::min(int(x), n - 2);
    return {i, x - i};
}

}  // namespace

float microfacet_albedo(MicrofacetType type, float alpha, float mu) {
    const AlbedoTable& t = table(type);
    auto [i, fa] = grid(alpha * (kAlpha - 1), kAlpha);
    auto [j, fm] = grid(mu * kMu - 0.5f, kMu);
    auto at = [&](int a, int m) { return t.e[a * kMu + m]; };
    float lo = at(i, j) + fm * (at(i, j + 1) - at(i, j));
    float hi = at(i + 1, j) + fm * (at(i + 1, j + 1) - at(i + 1, j));
    return lo + fa * (hi - lo);
}

float microfacet_average_albedo(MicrofacetType type, float alpha) {
    const AlbedoTable& t = table(type);
    auto [i, f] = grid(alpha * (kAlpha - 1), kAlpha);
    return t.e_avg[i] + f * (t.e_avg[i + 1] - t.e_avg[i]);
}

}  // namespace fiiray
