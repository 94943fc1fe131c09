// End-to-end `btf pipeline` on a reduced setup: every stage for real — the planner, the
// simulated GRBL board on a pty driven by the capture runner, the Embree camera, the fit,
// held-out renders, synthesis — and the report with every file it links.
#include <algorithm>
#include <catch2/catch.hpp>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/gif.h"
#include "core/image.h"
#include "dataset/dataset.h"
#include "pipeline/pipeline.h"
#include "pipeline/report.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
    const fs::path p =
        fs::temp_directory_path() / ("btf-pipeline-" + name + "-" + std::to_string(::getpid()));
    fs::remove_all(p);
    fs::create_directories(p);
    return p;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

/// 1 + 4 + 4 views, 1 + 4 lights: 45 pairs, some too close for the rig (excluded).
fs::path write_sampling(const fs::path& dir) {
    const fs::path p = dir / "rings.yaml";
    std::ofstream(p) << "name: reduced\n"
                        "views:\n"
                        "  - {theta_deg: 0, count: 1}\n"
                        "  - {theta_deg: 25, count: 4}\n"
                        "  - {theta_deg: 50, count: 4, phi_offset_deg: 45}\n"
                        "lights:\n"
                        "  - {theta_deg: 0, count: 1}\n"
                        "  - {theta_deg: 40, count: 4, phi_offset_deg: 20}\n";
    return p;
}

}  // namespace

TEST_CASE("pipeline: reduced run through the pty rig, Embree camera, fit, synthesis, report") {
    const fs::path dir = scratch("e2e");
    PipelineOptions o;
    o.sampling = write_sampling(dir).string();
    o.surface = "coins:seed=5";
    o.size = 32;
    o.spp = 2;
    o.out = dir / "out";
    o.frames = 6;
    o.examples = 3;
    o.ranks = "energy";  // the bound below is the energy criterion's
    o.energy = 0.999;
    o.quiet = true;
    const PipelineReport r = run_pipeline(o);
    CHECK(r.rank_choice == "energy");

    // Plan: the optimized order beats the naive one (each counted the same captures).
    CHECK(r.pairs == 45);
    CHECK(r.scheduled + r.excluded == r.pairs);
    CHECK(r.optimized_s < r.naive_s);
    CHECK(r.time_scale >= 1);
    CHECK(r.capture_mode.find("pseudo-terminal") != std::string::npos);

    // Dataset complete: every scheduled pair captured, the others recorded as excluded.
    const Dataset d = read_dataset(o.out / "dataset");
    CHECK(d.count(SampleStatus::Captured) == r.scheduled);
    CHECK(d.count(SampleStatus::Excluded) == r.excluded);
    CHECK(d.count(SampleStatus::Missing) == 0);
    CHECK(d.width == 32);

    // Held-out directions rendered fresh lie between the samples; the model interpolates
    // them. Threshold: at 32² with spp 2, neighbouring samples are 25° apart, so parallax and
    // moving shadows dominate the error; the nearest sample reaches ~20 dB on this surface and
    // the model must do better than it, and stay above 20 dB.
    REQUIRE(r.heldout_eval.methods.size() == 4);
    const double tt = r.heldout_eval.methods[0].psnr_db,
                 nearest = r.heldout_eval.methods[2].psnr_db;
    INFO("held-out PSNR " << tt << " dB, nearest " << nearest << " dB");
    CHECK(tt > 20.0);
    CHECK(tt > nearest);
    CHECK(r.heldout_pairs > 0);
    // On the captured set the energy criterion (0.999 per mode) bounds the error:
    // ||D − D̂||² ≤ 2 · 0.001 ||D||², so PSNR ≥ 20 log10(peak/rms) + 27 dB; peak/rms ≥ 1.
    CHECK(r.captured_eval.methods[0].psnr_db > 27.0);

    // Rank sweep: more ranks never fit the captured set worse.
    REQUIRE(r.sweep.size() >= 3);
    for (size_t i = 1; i < r.sweep.size(); ++i)
        if (r.sweep[i].view_rank >= r.sweep[i - 1].view_rank &&
            r.sweep[i].light_rank >= r.sweep[i - 1].light_rank)
            CHECK(r.sweep[i].captured_psnr >= r.sweep[i - 1].captured_psnr - 1e-6);

    // The report and every file it links.
    const fs::path page = o.out / "report.html";
    REQUIRE(fs::exists(page));
    const std::string html = slurp(page);
    const auto links = linked_files(html);
    CHECK(links.size() >= 10);
    for (const auto& l : links) {
        INFO(l);
        CHECK(fs::exists(o.out / l));
        if (fs::is_regular_file(o.out / l)) CHECK(fs::file_size(o.out / l) > 0);
    }
    for (const char* must : {"schedule_plot.svg", "captures.png", "basis.png", "rank_plot.svg",
                             "storage_plot.svg", "orbit.gif", "heldout_0_error.png"})
        CHECK(html.find(must) != std::string::npos);
    CHECK(html.find("nan") == std::string::npos);
    // Held-out examples under different lights, each error image on the page, one legend
    // bar labelled in the images' units, and the tables said in words.
    REQUIRE(r.examples.size() == 3);
    const Dataset held = read_dataset(o.out / "heldout");
    std::vector<Direction> held_lights;
    for (const auto& e : held.entries)
        if (std::none_of(held_lights.begin(), held_lights.end(), [&](const Direction& seen) {
                return seen.angle_to(e.light_requested).value < 1e-6;
            }))
            held_lights.push_back(e.light_requested);
    INFO(held_lights.size() << " held-out lights");
    size_t distinct = 0;
    for (size_t i = 0; i < r.examples.size(); ++i) {
        CHECK(fs::exists(o.out / r.examples[i].error_png));
        CHECK(html.find("src=\"" + r.examples[i].error_png + "\"") != std::string::npos);
        bool is_new = true;
        for (size_t j = 0; j < i; ++j)
            is_new = is_new && r.examples[i].light.angle_to(r.examples[j].light).value > 1e-6;
        distinct += is_new;
    }
    CHECK(distinct == std::min<size_t>(3, held_lights.size()));
    CHECK(distinct >= 2);
    CHECK(r.error_scale > 0);
    REQUIRE(r.error_legend == "error_legend.svg");
    CHECK(html.find("src=\"error_legend.svg\"") != std::string::npos);
    CHECK(slurp(o.out / r.error_legend).find("radiance") != std::string::npos);
    CHECK(html.find("What the tables show") != std::string::npos);

    // Images: the contact sheet and an example decode; the GIF holds every frame.
    const Image sheet = read_image(o.out / "captures.png");
    CHECK(sheet.width() > 5 * 32 / 2);
    const Image truth = read_image(o.out / "heldout_0_truth.png");
    CHECK(truth.width() == 32);
    CHECK(count_frames(o.out / "orbit.gif") == o.frames);
    CHECK(html.find("cylinder/animation.gif") != std::string::npos);
    CHECK(count_frames(o.out / "cylinder" / "animation.gif") == o.frames);
    CHECK(fs::exists(o.out / "cylinder" / "frame_0005.png"));
    CHECK(fs::exists(o.out / "frames" / "frame_005.png"));
    CHECK(fs::exists(o.out / "model.ttex"));

    // A second run into the same folder replaces the pipeline's outputs; its ranks are
    // chosen by cross-validation (the default), the table in the report.
    o.no_rig = true;
    o.frames = 2;
    o.ranks = "auto";
    const PipelineReport again = run_pipeline(o);
    CHECK(again.captured == again.pairs);
    CHECK(again.capture_mode.find("render-only") != std::string::npos);
    CHECK(again.rank_choice == "auto");
    REQUIRE(again.cross_validation.rows.size() >= 3);
    CHECK(again.cross_validation.rows[again.cv_chosen].ranks.view == again.view_rank);
    CHECK(again.cross_validation.rows[again.cv_chosen].ranks.light == again.light_rank);
    CHECK(again.model_bytes > 0);
    CHECK(again.dataset_bytes > 0);
    const std::string again_html = slurp(page);
    CHECK(again_html.find("chosen by cross-validation") != std::string::npos);
    CHECK(again_html.find("Cross-validation on the captures") != std::string::npos);
    // Render-only captures every pair: the rig's exclusions are said to be rendered.
    CHECK(again.dataset_excluded == 0);
    CHECK(again_html.find("render-only, so the") != std::string::npos);
    CHECK_FALSE(fs::exists(o.out / "frames" / "frame_005.png"));
    CHECK_FALSE(fs::exists(o.out / "cylinder" / "frame_0005.png"));
    CHECK(count_frames(o.out / "cylinder" / "animation.gif") == 2);
    fs::remove_all(dir);
}

TEST_CASE("pipeline: bad options and a foreign folder are input errors") {
    const fs::path dir = scratch("bad");
    PipelineOptions o;
    o.out = dir / "out";
    o.quiet = true;
    o.size = 4;
    CHECK_THROWS_AS(run_pipeline(o), InputError);
    o.size = 16;
    o.sampling = (dir / "missing.yaml").string();
    CHECK_THROWS_AS(run_pipeline(o), InputError);
    // A non-dataset folder where the pipeline keeps its dataset is never deleted.
    o.sampling = write_sampling(dir).string();
    fs::create_directories(o.out / "dataset");
    std::ofstream(o.out / "dataset" / "precious.txt") << "keep";
    o.no_rig = true;
    CHECK_THROWS_AS(run_pipeline(o), InputError);
    CHECK(fs::exists(o.out / "dataset" / "precious.txt"));
    fs::remove_all(dir);
}
