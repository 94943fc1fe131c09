// Procedural heightfields: test surfaces with exact answers (flat, vgroove, sinusoid, block)
// and realistic ones (coins, corn). Pure functions of their parameters (and seed); every
// surface tiles: its edges are periodic.
#pragma once

#include <cstdint>

#include "simulator/heightfield.h"

namespace btf {

struct FlatParams {
    int size = 64;
    double albedo = 0.8;
    double height = 0.0;
};
/// A flat plane at `height`.
Heightfield make_flat(const FlatParams& p);

struct VGrooveParams {
    int size = 64;          ///< tile size in texels (a multiple of period)
    int period = 16;        ///< groove period along x in texels (even)
    double slope_deg = 45;  ///< facet slope from the base plane
    double albedo = 0.8;
};
/// Symmetric V-grooves running along y: ridges at z = 0 on x = k * period, valleys of
/// depth period/2 * tan(slope) half way between.
Heightfield make_vgroove(const VGrooveParams& p);

struct SinusoidParams {
    int size = 64;           ///< tile size (a multiple of period)
    int period = 32;         ///< wavelength along x in texels
    double amplitude = 2.0;  ///< h(x) = amplitude * sin(2 pi x / period)
    double albedo = 0.8;
};
Heightfield make_sinusoid(const SinusoidParams& p);

struct BlockParams {
    int size = 64;
    int width = 16;  ///< the block's top is the square [c - width/2, c + width/2]², c = size/2
    double height = 8.0;  ///< top height; the sides slope over one texel
    double albedo_top = 1.0, albedo_base = 0.0;
};
/// One raised square block on a plane (for parallax tests); the sides get albedo_base.
Heightfield make_block(const BlockParams& p);

struct CoinsParams {
    int size = 256;
    uint64_t seed = 1;
    int count = 14;  ///< coins to place (fewer if they do not fit)
    /// Scale of the metals' GGX roughness (alpha 0.18–0.26 at 1): larger is blurrier
    /// highlights, which a sampling of the hemisphere resolves better.
    double roughness = 1;
};
/// A tray of coins of a few sizes at random positions and rotations, each with a raised rim,
/// a bead ring and an embossed emblem, metallic (GGX lobe over a coloured base), lying on a
/// dark woven cloth.
Heightfield make_coins(const CoinsParams& p);

struct CornParams {
    int size = 256;
    uint64_t seed = 1;
    int rows = 12;     ///< kernel rows along y
    int kernels = 14;  ///< kernels per row
};
/// Rows of rounded kernels with colour variation, as on a cob; rows run along y.
Heightfield make_corn(const CornParams& p);

}  // namespace btf
