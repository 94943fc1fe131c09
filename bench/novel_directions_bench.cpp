// novel_directions_bench: held-out PSNR of novel directions on simulated captures (coins and
// corn at --size, the default 777 = 37 × 21 sampling, the pipeline's held-out set between the
// rings rendered fresh). Two tables per surface:
//  1. the interpolation of the factor rows (and of the blend baseline): the triangulation
//     (the old scheme), the ring interpolation (cubic), its linear order and `auto`, at the
//     same ranks (equal storage);
//  2. the rank choice: each candidate of the pipeline's grid fitted on all captures and scored
//     on the held-out set (the truth), beside cross-validation's estimate for several
//     hold-out settings and the ranks each would choose (--auto-margin 0.25 dB);
//  3. --ranks auto's default candidates (the grid and the full ranks with the pixel mode
//     truncated), cross-validated and scored against the truth, and the choice.
// Usage: bench_novel_directions [--size N] [--surface SPEC|both] [--spp K] [--no-shadows]
// (SPEC a surface spec, e.g. coins:roughness=3 for highlights blurrier than the sampling)
#include <fmt/format.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "bench/bench_timing.h"
#include "core/sampling.h"
#include "fitting/cross_validation.h"
#include "fitting/evaluation.h"
#include "fitting/tensor_texture.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"

using namespace btf;
using namespace btf::bench;

namespace {

DatasetTensor render(const Renderer& renderer, const Sampling& s, uint64_t seed) {
    DatasetTensor t;
    for (const auto& v : s.views) t.views.push_back(v.direction);
    for (const auto& l : s.lights) t.lights.push_back(l.direction);
    const int V = int(t.views.size()), L = int(t.lights.size());
    t.tensor = DataTensor(V, L, renderer.image_width(), renderer.image_height(), 3);
    for (int v = 0; v < V; ++v)
        for (int l = 0; l < L; ++l)
            t.tensor.set_image(
                v, l,
                renderer
                    .render(t.views[size_t(v)], t.lights[size_t(l)], seed + uint64_t(v * 1000 + l))
                    .data());
    return t;
}

void run_surface(const std::string& surface, int size, int spp, bool shadows) {
    RenderOptions ro;
    ro.size = size;
    ro.spp = spp;
    ro.shadows = shadows;
    const Renderer renderer(make_surface(surface), ro);
    const Sampling sampling = load_sampling("tensortextures-777");
    const auto t0 = Clock::now();
    const DatasetTensor train = render(renderer, sampling, 1);
    const DatasetTensor held = render(renderer, heldout_sampling(sampling), 0x5eed000);
    std::printf(
        "\n== %s%s, %dx%d, spp %d: %d x %d captures, %d x %d held out (rendered in %.1f s)\n",
        surface.c_str(), shadows ? "" : " without shadows", train.tensor.width(),
        train.tensor.height(), spp, train.tensor.views(), train.tensor.lights(),
        held.tensor.views(), held.tensor.lights(), seconds_since(t0));
    const int V = train.tensor.views(), L = train.tensor.lights();
    const std::vector<TuckerRanks> grid = default_rank_grid(V, L);

    // The truth: each candidate fitted on everything, scored on the held-out renders.
    std::printf(
        "ranks       .ttex MB  held-out PSNR (dB): tensortexture by interpolation | blend\n"
        "                      triangulation   rings  rings-linear    auto |  triangulation   "
        "rings  rings-linear\n");
    std::vector<double> truth_db;
    for (const TuckerRanks& r : grid) {
        TuckerOptions o;
        o.ranks = r;
        DataTensor D = train.tensor;
        const TensorTexture m = fit_tensor_texture(D, train.views, train.lights, o);
        double tt[4] = {0, 0, 0, 0}, blend[3] = {0, 0, 0};
        int k = 0;
        for (InterpolationScheme s :
             {InterpolationScheme::Triangulation, InterpolationScheme::Rings,
              InterpolationScheme::RingsLinear, InterpolationScheme::Auto}) {
            EvaluationOptions eo;
            eo.interpolation = s;
            const Evaluation e = evaluate_model(m, held, &train, eo);
            tt[k] = e.methods[0].psnr_db;
            if (k < 3) blend[k] = e.methods[3].psnr_db;
            ++k;
        }
        truth_db.push_back(tt[3]);
        std::printf("(%2d, %2d)   %8.2f  %13.2f %7.2f %13.2f %7.2f | %14.2f %7.2f %13.2f\n", r.view,
                    r.light, ttex_half_bytes(V, L, train.tensor.pixels(), r) / 1e6, tt[0], tt[1],
                    tt[2], tt[3], blend[0], blend[1], blend[2]);
        std::fflush(stdout);
    }
    double best = -1e300;
    for (double d : truth_db) best = std::max(best, d);

    // Cross-validation settings: (every k-th sample of each ring held out, folds).
    struct Setting {
        int every, folds;
    };
    for (Setting st : {Setting{4, 1}, Setting{4, 4}}) {
        CrossValidationOptions co;
        co.candidates = grid;
        co.every = st.every;
        co.folds = st.folds;
        const auto c0 = Clock::now();
        const CrossValidation cv = cross_validate(train.tensor, train.views, train.lights, co);
        const double seconds = seconds_since(c0);
        for (double order : {0.0, 1.0, 1.5, 2.0}) {
            CrossValidation corrected = cv;
            for (auto& r : corrected.rows) {
                const double fit_ms = r.fit_rmse * r.fit_rmse, held_ms = r.rmse * r.rmse;
                r.spacing_corrected_psnr_db = psnr_db(
                    cv.peak, std::sqrt(std::min(held_ms, fit_ms) +
                                       std::max(0.0, held_ms - fit_ms) / std::pow(2.0, order)));
            }
            const size_t chosen = choose_by_margin(corrected, 0.25);
            std::string row;
            for (const auto& r : corrected.rows)
                row += fmt::format(" {:6.2f}", r.spacing_corrected_psnr_db);
            std::printf(
                "cv every %d, %d fold%s (%4.1f s), order %.1f:%s -> (%d, %d): true %.2f dB, %.2f "
                "below the best\n",
                st.every, cv.folds, cv.folds == 1 ? " " : "s", seconds, order, row.c_str(),
                corrected.rows[chosen].ranks.view, corrected.rows[chosen].ranks.light,
                truth_db[chosen], best - truth_db[chosen]);
        }
        std::fflush(stdout);
    }

    // 3. The default candidates of --ranks auto: the grid and the full ranks with the pixel
    // mode truncated (pixel_rank_grid), each scored against the truth.
    CrossValidationOptions jo;
    jo.candidates = pixel_rank_grid(grid, V, L, train.tensor.pixels());
    const CrossValidation jcv = cross_validate(train.tensor, train.views, train.lights, jo);
    const size_t jchosen = choose_by_margin(jcv, 0.25);
    double jbest = -1e300;
    std::vector<double> jtruth;
    std::printf("ranks (view, light, pixel)  .ttex MB  cv at full spacing  true held-out (dB)\n");
    for (size_t i = 0; i < jcv.rows.size(); ++i) {
        TuckerOptions o;
        o.ranks = jo.candidates[i];
        DataTensor D = train.tensor;
        const TensorTexture m = fit_tensor_texture(D, train.views, train.lights, o);
        jtruth.push_back(evaluate_model(m, held, &train, EvaluationOptions{}).methods[0].psnr_db);
        jbest = std::max(jbest, jtruth.back());
        std::printf("%s(%2d, %2d, %3d)             %8.2f  %18.2f  %18.2f\n",
                    i == jchosen ? "* " : "  ", o.ranks->view, o.ranks->light, o.ranks->pixel,
                    jcv.rows[i].storage_bytes / 1e6, jcv.rows[i].spacing_corrected_psnr_db,
                    jtruth.back());
    }
    std::printf(
        "joint choice (%d, %d, %d): %.2f MB, true %.2f dB: %.2f below the best, %.2f "
        "below full rank (%.2f dB, %.2f MB)\n",
        jo.candidates[jchosen].view, jo.candidates[jchosen].light, jo.candidates[jchosen].pixel,
        jcv.rows[jchosen].storage_bytes / 1e6, jtruth[jchosen], jbest - jtruth[jchosen],
        truth_db.back() - jtruth[jchosen], truth_db.back(),
        ttex_half_bytes(V, L, train.tensor.pixels(), grid.back()) / 1e6);
    std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
    int size = 64, spp = 4;
    bool shadows = true;
    std::string surface = "both";
    for (int i = 1; i < argc; ++i) {
        if (!std::strcmp(argv[i], "--no-shadows")) {
            shadows = false;
            continue;
        }
        if (i + 1 == argc) break;
        if (!std::strcmp(argv[i], "--size"))
            size = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--spp"))
            spp = std::atoi(argv[i + 1]);
        else if (!std::strcmp(argv[i], "--surface"))
            surface = argv[i + 1];
        else
            continue;
        ++i;
    }
    if (surface == "both") {
        for (const char* s : {"coins", "corn"}) run_surface(s, size, spp, shadows);
    } else {
        run_surface(surface, size, spp, shadows);
    }
    return 0;
}
