#include "fiiray/distribution.h"
#include <algorithm>
#include <cmath>
#include <cstddef>

namespace fiiray {

Distribution1D::Distribution1D(const std::vector<double>& weights) : cdf_(weights.size() + 1) {
    double sum = 0;
    for (double w : weights) sum += w;
    total_ = sum;
    const bool uniform = !(sum > 0);
    const double n = double(weights.size());
    cdf_[0] = 0;
    double running = 0;
    for (size_t i = 0; i < weights.size(); ++i) {
        running += uniform ? 1.0 : weights[i];
        cdf_[i + 1] = running / (uniform ? n : sum);
    }
    if (!weights.empty()) cdf_.back() = 1.0;
    const size_t cells = std::max<size_t>(1, weights.size());
    guide_.resize(cells + 1);
    for (size_t k = 0; k <= cells; ++k)
        guide_[k] = uint32_t(std::upper_bound(cdf_.begin(), cdf_.end(), double(k) / double(cells)) - cdf_.begin());
}

size_t Distribution1D::sample_discrete(double u, double* u_remapped) const {
    // The last cdf entry below or at u; zero-weight items are never chosen.
    const size_t cells = guide_.size() - 1;
    const size_t k = std::min(size_t(std::max(u, 0.0) * double(cells)), cells - 1);
    auto first = cdf_.begin() + guide_[k], last = cdf_.begin() + std::min<size_t>(guide_[k + 1] + 1, cdf_.size());
    size_t i = size_t(std::upper_bound(first, last, u) - cdf_.begin());
    const size_t n = size();
    i = std::clamp<size_t>(i, 1, n) - 1;
    while (pmf(i) == 0 && i + 1 < n) ++i;
    if (u_remapped) *u_remapped = std::clamp((u - cdf_[i]) / pmf(i), 0.0, std::nextafter(1.0, 0.0));
    return i;
}

float Distribution1D::sample_continuous(float u, float* pdf, size_t* cell) const {
    double rest;
    size_t i = sample_discrete(u, &rest);
    const double n = double(size());
    if (pdf) *pdf = float(pmf(i) * n);
    if (cell) *cell = i;
    return std::min(float((double(i) + rest) / n), std::nextafter(1.0f, 0.0f));
}

float Distribution1D::pdf_continuous(float x) const {
    size_t i = std::min(size_t(std::max(x, 0.0f) * float(size())), size() - 1);
    return float(pmf(i) * double(size()));
}

Distribution2D::Distribution2D(const std::vector<double>& weights, int width, int height) {
    rows_.reserve(size_t(height));
    std::vector<double> row_totals(static_cast<size_t>(height));
    for (int y = 0; y < height; ++y) {
        std::vector<double> row(weights.begin() + std::ptrdiff_t(y) * width, weights.begin() + std::ptrdiff_t(y + 1) * width);
        rows_.emplace_back(row);
        row_totals[size_t(y)] = rows_.back().total();
    }
    marginal_ = Distribution1D(row_totals);
}

Vec2 Distribution2D::sample(Vec2 u, float* pdf) const {
    float pdf_v, pdf_u;
    size_t row;
    float v = marginal_.sample_continuous(u.y, &pdf_v, &row);
    float x = rows_[row].sample_continuous(u.x, &pdf_u);
    *pdf = pdf_v * pdf_u;
    return {x, v};
}

float Distribution2D::pdf(Vec2 uv) const {
    size_t row = std::min(size_t(std::max(uv.y, 0.0f) * float(rows_.size())), rows_.size() - 1);
    return marginal_.pdf_continuous(uv.y) * rows_[row].pdf_continuous(uv.x);
}

size_t Distribution2D::memory_bytes() const {
    size_t per_row = rows_.empty() ? 0 : (rows_[0].size() + 1) * sizeof(double);
    return rows_.size() * per_row + (marginal_.size() + 1) * sizeof(double);
}

}  // namespace fiiray
