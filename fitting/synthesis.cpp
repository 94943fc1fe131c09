#include "fitting/synthesis.h"

#include <fmt/format.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <numbers>

#include "core/error.h"
#include "fitting/block_kernels.h"

namespace btf {

namespace {

// Pixels per parallel task: big enough to amortise scheduling, small enough to share
// the work between the cores.
constexpr size_t kSynthesisChunk = 16384;

// sum_i w_i · U.row(index_i): an interpolated factor row.
Eigen::VectorXf interpolated_row(const Eigen::MatrixXf& U, const InterpolationWeights& w) {
    Eigen::VectorXf row = Eigen::VectorXf::Zero(U.cols());
    for (int k = 0; k < w.count; ++k) row += float(w.weight[k]) * U.row(w.index[k]).transpose();
    return row;
}

void clamp_negative(float* x, size_t n) {
    for (size_t i = 0; i < n; ++i) x[i] = std::max(x[i], 0.0f);
}

}  // namespace

Synthesizer::Synthesizer(const TensorTexture& model, InterpolationScheme scheme)
    : model_(model), view_mesh_(model.views, scheme), light_mesh_(model.lights, scheme) {}

std::vector<float> Synthesizer::coefficients(const Direction& view, const Direction& light) const {
    const TuckerModel& t = model_.tucker;
    const Eigen::VectorXf a = interpolated_row(t.U_view, view_mesh_.weights(view));
    const Eigen::VectorXf b = interpolated_row(t.U_light, light_mesh_.weights(light));
    std::vector<float> c = t.coefficients(a.data(), b.data());
    if (!t.pixel_truncated()) return c;
    const Eigen::VectorXf cz = t.Z * Eigen::Map<const Eigen::VectorXf>(c.data(), long(c.size()));
    return std::vector<float>(cz.data(), cz.data() + cz.size());
}

void Synthesizer::render(const Direction& view, const Direction& light, float* out) const {
    const TuckerModel& t = model_.tucker;
    const std::vector<float> c = coefficients(view, light);
    const float* images = t.pixel_truncated() ? t.U_pixel.data() : t.basis.data();
    const size_t P = t.pixels, chunks = (P + kSynthesisChunk - 1) / kSynthesisChunk;
    tbb::parallel_for(size_t(0), chunks, [&](size_t i) {
        const size_t begin = i * kSynthesisChunk, len = std::min(kSynthesisChunk, P - begin);
        combine_rows(c.data(), int(c.size()), images + begin, P, out + begin, len);
        clamp_negative(out + begin, len);
    });
}

void Synthesizer::render_batch(const std::vector<PathFrame>& frames, float* out) const {
    if (frames.empty()) return;
    const TuckerModel& t = model_.tucker;
    const std::vector<float> first = coefficients(frames[0].view, frames[0].light);
    const int n = int(first.size());
    std::vector<float> C(frames.size() * size_t(n));
    std::copy(first.begin(), first.end(), C.begin());
    for (size_t f = 1; f < frames.size(); ++f) {
        const std::vector<float> c = coefficients(frames[f].view, frames[f].light);
        std::copy(c.begin(), c.end(), C.begin() + ptrdiff_t(f * size_t(n)));
    }
    combine_images(C.data(), int(frames.size()), n,
                   t.pixel_truncated() ? t.U_pixel.data() : t.basis.data(), t.pixels, out, true);
}

void combine_images(const float* C, int rows, int n, const float* images, size_t pixels, float* out,
                    bool non_negative) {
    tbb::enumerable_thread_specific<KernelScratch> scratch;
    const size_t chunks = (pixels + kSynthesisChunk - 1) / kSynthesisChunk;
    tbb::parallel_for(size_t(0), chunks, [&](size_t i) {
        const size_t begin = i * kSynthesisChunk, len = std::min(kSynthesisChunk, pixels - begin);
        project_rows(C, rows, n, images + begin, pixels, out + begin, pixels, len, scratch.local());
        if (non_negative)
            for (int r = 0; r < rows; ++r) clamp_negative(out + size_t(r) * pixels + begin, len);
    });
}

Image Synthesizer::render(const Direction& view, const Direction& light) const {
    Image image(model_.width, model_.height, model_.channels);
    render(view, light, image.data());
    return image;
}

std::vector<PathFrame> orbit_path(const Direction& view, const Direction& light, int frames,
                                  bool move_view, bool move_light) {
    if (frames <= 0)
        throw InputError("orbit", fmt::format("{} frames is not a positive count", frames));
    std::vector<PathFrame> path;
    for (int i = 0; i < frames; ++i) {
        const double turn = 2 * std::numbers::pi * i / frames;
        auto rotate = [&](const Direction& d, bool move) {
            return move ? Direction::from_spherical(d.theta(), Radians(d.phi().value + turn)) : d;
        };
        path.push_back({rotate(view, move_view), rotate(light, move_light)});
    }
    return path;
}

std::filesystem::path frame_path(const std::filesystem::path& pattern, int frame, int frames) {
    std::string name = pattern.filename().string();
    const int digits = std::max(4, int(std::to_string(std::max(frames - 1, 0)).size()));
    const size_t hash = name.find('#');
    if (hash == std::string::npos) {
        const std::string stem = pattern.stem().string(), ext = pattern.extension().string();
        name = fmt::format("{}_{:0{}d}{}", stem, frame, digits, ext);
    } else {
        size_t end = hash;
        while (end < name.size() && name[end] == '#') ++end;
        const int width = std::max(int(end - hash), int(std::to_string(frames - 1).size()));
        name = name.substr(0, hash) + fmt::format("{:0{}d}", frame, width) + name.substr(end);
    }
    return pattern.parent_path() / name;
}

std::vector<std::filesystem::path> render_path(const Synthesizer& synth,
                                               const std::vector<PathFrame>& path,
                                               const std::filesystem::path& pattern,
                                               const std::function<void()>& progress) {
    std::vector<std::filesystem::path> written;
    for (size_t i = 0; i < path.size(); ++i) {
        const PathFrame& f = path[i];
        const Image image = synth.render(f.view, f.light);
        const ImageAttributes attributes = {{"btf:view_theta_deg", f.view.theta_deg().value},
                                            {"btf:view_phi_deg", f.view.phi_deg().value},
                                            {"btf:light_theta_deg", f.light.theta_deg().value},
                                            {"btf:light_phi_deg", f.light.phi_deg().value},
                                            {"btf:frame", int(i)}};
        written.push_back(frame_path(pattern, int(i), int(path.size())));
        write_image(written.back(), image, attributes);
        if (progress) progress();
    }
    return written;
}

}  // namespace btf
