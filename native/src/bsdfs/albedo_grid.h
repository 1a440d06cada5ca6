// A directional albedo E(roughness, mu) tabulated for energy compensation and layering, with its
// cosine-weighted average E_avg(roughness) = int E 2 mu dmu. Nodes lie on square-root grids:
// mu = x^2 (dense at grazing angles, where albedos change fastest; the first node at mu = 1e-4)
// and roughness = y^2 (dense where smooth surfaces change fastest). Looked up bilinearly in
// (y, x); the averages integrate the table as it is looked up, so a lobe normalised by
// 1 - E_avg matches its lookups exactly even where 1 - E_avg is tiny.
#pragma once
#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace fiiray {

class AlbedoGrid {
public:
    static constexpr int kMu = 32, kRough = 32;
    static float mu_node(int j) {
        float x = float(j) / (kMu - 1);
        return std::max(x * x, 1e-4f);
    }
    static float roughness_node(int i) {
        float y = float(i) / (kRough - 1);
        return y * y;
    }

    // Fills node (i, j) with e(roughness_node(i), mu_node(j)) and integrates the averages.
    template <typename F>
    explicit AlbedoGrid(F&& e) : e_(kMu * kRough), e_avg_(kRough) {
        for (int i = 0; i < kRough; ++i)
            for (int j = 0; j < kMu; ++j) e_[i * kMu + j] = e(roughness_node(i), mu_node(j));
        // E_avg = int E 4 x^3 dx with E linear in x between nodes, by the midpoint rule.
        constexpr int sub = 16;
        for (int i = 0; i < kRough; ++i) {
            double avg = 0;
            for (int j = 0; j + 1 < kMu; ++j)
                for (int k = 0; k < sub; ++k) {
                    double t = (k + 0.5) / sub, x = (j + t) / (kMu - 1);
                    double e_x = e_[i * kMu + j] + t * (e_[i * kMu + j + 1] - e_[i * kMu + j]);
                    avg += e_x * 4 * x * x * x / ((kMu - 1) * sub);
                }
            e_avg_[i] = float(avg);
        }
    }

    // The roughness nodes around `roughness` and the weight of the upper one.
    static std::pair<int, float> roughness_cell(float roughness) {
        return cell(std::sqrt(std::max(roughness, 0.0f)) * (kRough - 1), kRough);
    }

    float operator()(float roughness, float mu) const {
        auto [i, fr] = roughness_cell(roughness);
        auto [j, fm] = cell(std::sqrt(std::max(mu, 0.0f)) * (kMu - 1), kMu);
        auto at = [&](int a, int m) { return e_[a * kMu + m]; };
        float lo = at(i, j) + fm * (at(i, j + 1) - at(i, j));
        float hi = at(i + 1, j) + fm * (at(i + 1, j + 1) - at(i + 1, j));
        return lo + fr * (hi - lo);
    }
    float average(float roughness) const {
        auto [i, f] = roughness_cell(roughness);
        return e_avg_[i] + f * (e_avg_[i + 1] - e_avg_[i]);
    }
    // The largest albedo tabulated at roughness node i, over every mu.
    float max_at_node(int i) const { return *std::max_element(e_.begin() + i * kMu, e_.begin() + (i + 1) * kMu); }

private:
    // Cell and weight of a coordinate on a grid of n nodes, clamped at the ends.
    static std::pair<int, float> cell(float x, int n) {
        x = std::clamp(x, 0.0f, float(n - 1));
        int i = std::min(int(x), n - 2);
        return {i, x - i};
    }
    std::vector<float> e_, e_avg_;
};

}  // namespace fiiray
