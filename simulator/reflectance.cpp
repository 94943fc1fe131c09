#include "simulator/reflectance.h"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace btf {

namespace {
constexpr float kInvPi = float(1.0 / std::numbers::pi);
}

float ggx_distribution(float cos_h, float alpha) {
    if (cos_h <= 0) return 0;
    float a2 = alpha * alpha;
    float d = cos_h * cos_h * (a2 - 1) + 1;
    return a2 * kInvPi / (d * d);
}

float ggx_smith_g1(float cos_w, float alpha) {
    if (cos_w <= 0) return 0;
    float a2 = alpha * alpha;
    return 2 * cos_w / (cos_w + std::sqrt(a2 + (1 - a2) * cos_w * cos_w));
}

Rgb evaluate_brdf(const Rgb& albedo, const GlossyLobe* lobe, const Eigen::Vector3f& n,
                  const Eigen::Vector3f& wi, const Eigen::Vector3f& wo) {
    float cos_i = n.dot(wi), cos_o = n.dot(wo);
    if (cos_i <= 0 || cos_o <= 0) return {0, 0, 0};
    Rgb f{albedo[0] * kInvPi, albedo[1] * kInvPi, albedo[2] * kInvPi};
    if (!lobe) return f;
    Eigen::Vector3f h = (wi + wo).normalized();
    float d = ggx_distribution(n.dot(h), lobe->alpha);
    float g = ggx_smith_g1(cos_i, lobe->alpha) * ggx_smith_g1(cos_o, lobe->alpha);
    float m = 1 - std::max(0.0f, wi.dot(h)), m2 = m * m;
    float schlick = m2 * m2 * m;
    float common = d * g / (4 * cos_i * cos_o);
    for (int c = 0; c < 3; ++c) f[c] += (lobe->f0[c] + (1 - lobe->f0[c]) * schlick) * common;
    return f;
}

}  // namespace btf
