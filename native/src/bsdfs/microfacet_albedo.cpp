#include "microfacet_albedo.h"
#include <algorithm>
#include <array>
#include "fiiray/sampling.h"

namespace fiiray {
namespace {

// mu = x^2 with x at j / (kMu - 1), dense at grazing angles where E changes fastest (the first
// node at mu = 1e-4); alpha = y^2 with y at i / (kAlpha - 1), dense where smooth surfaces change
// fastest.
constexpr int kMu = 32, kAlpha = 32;
constexpr int kStrata = 32;  // per axis of the visible-normal quadrature

struct AlbedoTable {
    std::array<float, kMu * kAlpha> e;
    std::array<float, kAlpha> e_avg;

    explicit AlbedoTable(MicrofacetType type) {
        for (int i = 0; i < kAlpha; ++i) {
            float y = float(i) / (kAlpha - 1), alpha = y * y;
            Microfacet mf(type, alpha, alpha);
            for (int j = 0; j < kMu; ++j) {
                float x = float(j) / (kMu - 1), mu = std::max(x * x, 1e-4f);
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
            }
            // E_avg = int E 2 mu dmu = int E 4 x^3 dx of the table as looked up (linear in x):
            // the compensation lobe's normalisation must match the lookups exactly, as 1 - E_avg
            // is tiny for smooth surfaces and divides the lobe.
            double avg = 0;
            constexpr int sub = 16;
            for (int j = 0; j + 1 < kMu; ++j)
                for (int k = 0; k < sub; ++k) {
                    double t = (k + 0.5) / sub, x = (j + t) / (kMu - 1);
                    double albedo = e[i * kMu + j] + t * (e[i * kMu + j + 1] - e[i * kMu + j]);
                    avg += albedo * 4 * x * x * x / ((kMu - 1) * sub);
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
    auto [i, fa] = grid(std::sqrt(std::max(alpha, 0.0f)) * (kAlpha - 1), kAlpha);
    auto [j, fm] = grid(std::sqrt(std::max(mu, 0.0f)) * (kMu - 1), kMu);
    auto at = [&](int a, int m) { return t.e[a * kMu + m]; };
    float lo = at(i, j) + fm * (at(i, j + 1) - at(i, j));
    float hi = at(i + 1, j) + fm * (at(i + 1, j + 1) - at(i + 1, j));
    return lo + fa * (hi - lo);
}

float microfacet_average_albedo(MicrofacetType type, float alpha) {
    const AlbedoTable& t = table(type);
    auto [i, f] = grid(std::sqrt(std::max(alpha, 0.0f)) * (kAlpha - 1), kAlpha);
    return t.e_avg[i] + f * (t.e_avg[i + 1] - t.e_avg[i]);
}

}  // namespace fiiray
