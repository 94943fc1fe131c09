#include "fitting/texel_shader.h"

#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace btf {

using Eigen::Vector2f;
using Eigen::Vector3f;

namespace {

// The per-pixel kernels, compiled twice (AVX2/FMA and the portable baseline) with the
// CPU's choice made once at load time: the build targets plain x86-64, and these short
// loops are where a frame's shading time goes. Written as element-wise loops and a dot
// product with eight explicit partial sums, which the compiler vectorises without being
// allowed to reassociate floats.
#define BTF_TEXEL_KERNEL __attribute__((target_clones("arch=haswell", "default")))

/// out[j] = sum_i w[i] · rows[i][j] for j < n: the bilinear blend of four texels' values.
BTF_TEXEL_KERNEL void blend4(const float* r0, const float* r1, const float* r2, const float* r3,
                             const float* w, float* out, int n) {
    const float w0 = w[0], w1 = w[1], w2 = w[2], w3 = w[3];
    for (int j = 0; j < n; ++j) out[j] = w0 * r0[j] + w1 * r1[j] + w2 * r2[j] + w3 * r3[j];
}

/// The dots of `rows` consecutive rows of length n with x: out[q] = rows_q · x.
BTF_TEXEL_KERNEL void dot_rows(const float* m, const float* x, int rows, int n, float* out) {
    for (int q = 0; q < rows; ++q) {
        const float* row = m + size_t(q) * size_t(n);
        float acc[8] = {0, 0, 0, 0, 0, 0, 0, 0};
        int k = 0;
        for (; k + 8 <= n; k += 8)
            for (int j = 0; j < 8; ++j) acc[j] += row[k + j] * x[k + j];
        float sum = 0;
        for (; k < n; ++k) sum += row[k] * x[k];
        out[q] =
            sum + ((acc[0] + acc[4]) + (acc[1] + acc[5])) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    }
}

/// out_i[r] = sum_s b[s] · rows_i[s · na + r] for `count` blocks of nb rows of na values:
/// the light mode contracted, vectorised along the view factors.
BTF_TEXEL_KERNEL void contract_blocks(const float* rows, const float* b, int nb, int na,
                                      size_t count, float* out) {
    for (size_t i = 0; i < count; ++i) {
        const float* t = rows + i * size_t(nb) * size_t(na);
        float* o = out + i * size_t(na);
        for (int r = 0; r < na; ++r) o[r] = b[0] * t[r];
        for (int q = 1; q < nb; ++q)
            for (int r = 0; r < na; ++r) o[r] += b[q] * t[q * na + r];
    }
}

/// w[r·nb + s] = a[r] · b[s].
BTF_TEXEL_KERNEL void outer(const float* a, int na, const float* b, int nb, float* w) {
    for (int r = 0; r < na; ++r)
        for (int s = 0; s < nb; ++s) w[r * nb + s] = a[r] * b[s];
}

}  // namespace

Vector2f hemisphere_to_square(const Vector3f& d) {
    const float s = std::abs(d.x()) + std::abs(d.y()) + std::max(d.z(), 0.0f);
    const float px = d.x() / s, py = d.y() / s;
    return {px + py, px - py};
}

Vector3f square_to_hemisphere(const Vector2f& q) {
    const float px = 0.5f * (q.x() + q.y()), py = 0.5f * (q.x() - q.y());
    return Vector3f(px, py, std::max(0.0f, 1 - std::abs(px) - std::abs(py))).normalized();
}

HemisphereTable::HemisphereTable(const DirectionInterpolator& mesh, const Eigen::MatrixXf& U, int n)
    : n_(n), cols_(int(U.cols())) {
    if (n < 2 || n > 4097)
        throw InputError("direction table size", fmt::format("{} must lie in [2, 4097]", n));
    rows_.assign(size_t(n) * size_t(n) * size_t(cols_), 0.0f);
    tbb::parallel_for(0, n, [&](int j) {
        for (int i = 0; i < n; ++i) {
            const Vector2f q(-1 + 2.0f * float(i) / float(n - 1),
                             -1 + 2.0f * float(j) / float(n - 1));
            const Vector3f d = square_to_hemisphere(q);
            const InterpolationWeights w = mesh.weights(Direction(d.x(), d.y(), d.z()));
            float* row = &rows_[(size_t(j) * size_t(n) + size_t(i)) * size_t(cols_)];
            for (int k = 0; k < w.count; ++k)
                for (int c = 0; c < cols_; ++c) row[c] += float(w.weight[k]) * U(w.index[k], c);
        }
    });
}

void HemisphereTable::lookup(const Vector3f& d, float* out) const {
    const Vector2f q = hemisphere_to_square(d);
    const float scale = 0.5f * float(n_ - 1);
    const float gx = std::clamp((q.x() + 1) * scale, 0.0f, float(n_ - 1));
    const float gy = std::clamp((q.y() + 1) * scale, 0.0f, float(n_ - 1));
    const int i = std::min(int(gx), n_ - 2), j = std::min(int(gy), n_ - 2);
    const float fx = gx - float(i), fy = gy - float(j);
    const size_t stride = size_t(cols_);
    const float* r00 = &rows_[(size_t(j) * size_t(n_) + size_t(i)) * stride];
    const float* r10 = r00 + stride;
    const float* r01 = r00 + size_t(n_) * stride;
    const float* r11 = r01 + stride;
    const float w[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    blend4(r00, r10, r01, r11, w, out, cols_);
}

TexelFootprint texel_footprint(float u, float v, int width, int height) {
    const float fx = (u - std::floor(u)) * float(width) - 0.5f;
    const float fy = (1 - (v - std::floor(v))) * float(height) - 0.5f;
    const float x0f = std::floor(fx), y0f = std::floor(fy);
    const float wx = fx - x0f, wy = fy - y0f;
    auto wrap = [](int i, int n) { return i < 0 ? i + n : (i >= n ? i - n : i); };
    const int x0 = wrap(int(x0f), width), x1 = wrap(int(x0f) + 1, width);
    const int y0 = wrap(int(y0f), height), y1 = wrap(int(y0f) + 1, height);
    return {{y0 * width + x0, y0 * width + x1, y1 * width + x0, y1 * width + x1},
            {(1 - wx) * (1 - wy), wx * (1 - wy), (1 - wx) * wy, wx * wy}};
}

TexelShader::TexelShader(const TensorTexture& model, const TexelShaderOptions& options)
    : model_(model),
      synth_(model),
      view_table_(synth_.view_interpolator(), model.tucker.U_view, options.table_size),
      light_table_(synth_.light_interpolator(), model.tucker.U_light, options.table_size),
      rv_(model.tucker.view_rank()),
      rl_(model.tucker.light_rank()),
      m_(rv_ * rl_) {
    const TuckerModel& t = model.tucker;
    const size_t P = t.pixels, C = size_t(model.channels), texels = P / C, M = size_t(m_);
    // With a truncated pixel mode the basis images exist only as Z · U_pixel: build them.
    std::vector<float> built;
    const float* images = t.basis.data();
    if (t.pixel_truncated()) {
        built.resize(M * P);
        tbb::parallel_for(0, m_, [&](int k) { t.basis_image(k, built.data() + size_t(k) * P); });
        images = built.data();
    }
    // The pyramid's sizes: halving (at least 1) down to a single texel.
    levels_.push_back({model.width, model.height, 0});
    while (levels_.back().width > 1 || levels_.back().height > 1) {
        const MipLevel& l = levels_.back();
        levels_.push_back({std::max(1, l.width / 2), std::max(1, l.height / 2),
                           l.first + size_t(l.width) * size_t(l.height)});
    }
    const MipLevel& last = levels_.back();
    const size_t block = C * M;  // floats per texel
    texels_.resize((last.first + size_t(last.width) * size_t(last.height)) * block);
    const size_t Rv = size_t(rv_), Rl = size_t(rl_);
    tbb::parallel_for(tbb::blocked_range<size_t>(0, texels, 512), [&](const auto& range) {
        for (size_t r = 0; r < Rv; ++r)
            for (size_t q = 0; q < Rl; ++q) {
                const float* image = images + (r * Rl + q) * P;  // basis image r·Rl + q
                const size_t k = q * Rv + r;                     // light-major in a texel
                for (size_t x = range.begin(); x < range.end(); ++x)
                    for (size_t c = 0; c < C; ++c) texels_[(x * C + c) * M + k] = image[x * C + c];
            }
    });
    for (size_t l = 1; l < levels_.size(); ++l) {
        const MipLevel &fine = levels_[l - 1], &coarse = levels_[l];
        tbb::parallel_for(0, coarse.height, [&](int y) {
            for (int x = 0; x < coarse.width; ++x) {
                float* out =
                    &texels_[(coarse.first + size_t(y) * size_t(coarse.width) + size_t(x)) * block];
                const float* in[4];
                for (int k = 0; k < 4; ++k) {
                    const int fx = (2 * x + (k & 1)) % fine.width,
                              fy = (2 * y + (k >> 1)) % fine.height;
                    in[k] = &texels_[(fine.first + size_t(fy) * size_t(fine.width) + size_t(fx)) *
                                     block];
                }
                const float quarter[4] = {0.25f, 0.25f, 0.25f, 0.25f};
                blend4(in[0], in[1], in[2], in[3], quarter, out, int(block));
            }
        });
    }
}

void TexelShader::shade(float u, float v, const Vector3f& view, const Vector3f& light, float* out,
                        Scratch& s, float lod) const {
    const int C = model_.channels;
    std::fill(out, out + C, 0.0f);
    if (view.z() <= 0 || light.z() <= 0) return;
    s.a.resize(size_t(rv_));
    s.b.resize(size_t(rl_));
    s.w.resize(size_t(m_));
    view_table_.lookup(view, s.a.data());
    light_table_.lookup(light, s.b.data());
    outer(s.b.data(), rl_, s.a.data(), rv_, s.w.data());  // light-major, as texels_
    shade_texels(texels_.data(), size_t(m_), u, v, lod, s.w.data(), out, s);
}

TexelShader::LightContraction TexelShader::contract_light(const Vector3f& light) const {
    LightContraction lc;
    contract_light(light, lc);
    return lc;
}

void TexelShader::contract_light(const Vector3f& light, LightContraction& lc) const {
    lc.dark = light.z() <= 0;
    if (lc.dark) return;
    std::vector<float> b(static_cast<size_t>(rl_));
    light_table_.lookup(light, b.data());
    const size_t blocks = texels_.size() / size_t(m_);  // (texel, channel)
    lc.values.resize(blocks * size_t(rv_));
    // One streaming pass over the basis, split into fixed chunks (the same for any thread
    // count, so the result is too).
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, blocks, 1024),
        [&](const auto& range) {
            contract_blocks(&texels_[range.begin() * size_t(m_)], b.data(), rl_, rv_,
                            range.end() - range.begin(), &lc.values[range.begin() * size_t(rv_)]);
        },
        tbb::simple_partitioner());
}

void TexelShader::shade(const LightContraction& light, float u, float v, const Vector3f& view,
                        float* out, Scratch& s, float lod) const {
    const int C = model_.channels;
    std::fill(out, out + C, 0.0f);
    if (light.dark || view.z() <= 0) return;
    s.a.resize(size_t(rv_));
    view_table_.lookup(view, s.a.data());
    shade_texels(light.values.data(), size_t(rv_), u, v, lod, s.a.data(), out, s);
}

void TexelShader::shade_texels(const float* data, size_t length, float u, float v, float lod,
                               const float* x, float* out, Scratch& s) const {
    // Blend the four texels (all channels' coefficient rows), then one dot per channel.
    const int C = model_.channels;
    const size_t stride = size_t(C) * length;
    s.blend.resize(stride);
    const int level = lod < 0.5f ? 0 : std::min(int(lod + 0.5f), int(levels_.size()) - 1);
    const MipLevel& l = levels_[size_t(level)];
    const TexelFootprint f = texel_footprint(u, v, l.width, l.height);
    const float* base = data + l.first * stride;
    blend4(base + size_t(f.texel[0]) * stride, base + size_t(f.texel[1]) * stride,
           base + size_t(f.texel[2]) * stride, base + size_t(f.texel[3]) * stride, f.weight,
           s.blend.data(), int(stride));
    dot_rows(s.blend.data(), x, C, int(length), out);
    for (int ch = 0; ch < C; ++ch) out[ch] = std::max(out[ch], 0.0f);  // as Synthesizer
}

void TexelShader::shade_reference(float u, float v, const Vector3f& view, const Vector3f& light,
                                  float* out) const {
    const int C = model_.channels;
    std::fill(out, out + C, 0.0f);
    if (view.z() <= 0 || light.z() <= 0) return;
    const TuckerModel& t = model_.tucker;
    const std::vector<float> c = synth_.coefficients(Direction(view.x(), view.y(), view.z()),
                                                     Direction(light.x(), light.y(), light.z()));
    const float* images = t.pixel_truncated() ? t.U_pixel.data() : t.basis.data();
    const TexelFootprint f = texel_footprint(u, v, model_.width, model_.height);
    for (int i = 0; i < 4; ++i)
        for (int ch = 0; ch < C; ++ch) {
            const size_t at = size_t(f.texel[i]) * size_t(C) + size_t(ch);
            float sum = 0;
            for (size_t k = 0; k < c.size(); ++k) sum += c[k] * images[k * t.pixels + at];
            out[ch] += f.weight[i] * sum;
        }
    for (int ch = 0; ch < C; ++ch) out[ch] = std::max(out[ch], 0.0f);
}

}  // namespace btf
