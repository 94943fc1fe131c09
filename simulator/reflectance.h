// Reflectance models of the simulated surfaces: a Lambertian base with an optional GGX
// microfacet lobe (Smith masking, Schlick Fresnel). Pure functions of unit vectors.
#pragma once

#include <Eigen/Core>

#include "simulator/heightfield.h"

namespace btf {

/// GGX normal distribution D(h) for roughness alpha; cos_h = n . h.
float ggx_distribution(float cos_h, float alpha);
/// Smith's separable masking term G1 for GGX; cos_w = n . w > 0.
float ggx_smith_g1(float cos_w, float alpha);

/// BRDF value f(wi, wo) (per steradian) of a Lambertian base of albedo `albedo` plus, when
/// `lobe` is not null, a GGX lobe; n is the shading normal, wi / wo point away from the
/// surface. Zero when either direction is below the surface.
Rgb evaluate_brdf(const Rgb& albedo, const GlossyLobe* lobe, const Eigen::Vector3f& n,
                  const Eigen::Vector3f& wi, const Eigen::Vector3f& wo);

}  // namespace btf
