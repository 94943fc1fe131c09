// End to end: simulated captures of the `coins` surface → dataset folders → `btf fit`,
// `btf synth`, `btf basis`, `btf eval` (the real program), with the PSNR checked against
// the bound the energy criterion guarantees and against the baselines on novel directions.
#include <fmt/format.h>
#include <sys/wait.h>

#include <catch2/catch.hpp>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/sampling.h"
#include "dataset/checksum.h"
#include "dataset/dataset.h"
#include "fitting/evaluation.h"
#include "fitting/ttex.h"
#include "simulator/renderer.h"
#include "simulator/surface.h"
#include "tests/btf_command.h"

using namespace btf;
namespace fs = std::filesystem;

namespace {

const fs::path kRoot = fs::path(BTF_BINARY_DIR) / "test_tmp" / "fit_e2e";

// Renders every pair of `sampling` except `excluded` into a dataset folder.
Dataset render_dataset(const fs::path& dir, const Sampling& sampling,
                       const std::vector<std::pair<int, int>>& excluded) {
    fs::remove_all(dir);
    RenderOptions ro;
    ro.size = 32;
    ro.spp = 2;
    const Renderer renderer(make_surface("coins:seed=7"), ro);
    Dataset d = make_dataset(dir, sampling, "simulated", "simulator coins:seed=7", 7,
                             renderer.image_width(), renderer.image_height(), 3);
    fs::create_directories(dir / "images");
    for (DatasetEntry& e : d.entries) {
        if (std::find(excluded.begin(), excluded.end(), std::make_pair(e.view, e.light)) !=
            excluded.end()) {
            e.status = SampleStatus::Excluded;
            e.reason = "camera and light too close";
            continue;
        }
        const Image image =
            renderer.render(e.view_requested, e.light_requested, uint64_t(e.view * 1000 + e.light));
        e.file = sample_file_name(e.view, e.light);
        write_image(dir / e.file, image, sample_attributes(d, e), {PixelFormat::Float, "zip"});
        e.checksum = file_checksum(dir / e.file);
        e.status = SampleStatus::Captured;
    }
    write_dataset_manifest(d);
    return d;
}

test::BtfRun run_btf(const std::string& args) {
    return test::run_btf("-q " + args);
}

}  // namespace

TEST_CASE("btf fit/synth/basis/eval on simulated captures") {
    fs::create_directories(kRoot);
    const Sampling train_sampling = make_ring_sampling(
        "train",
        {{Degrees(0), 1, Degrees(0)},
         {Degrees(20), 6, Degrees(0)},
         {Degrees(40), 6, Degrees(30)},
         {Degrees(60), 8, Degrees(0)}},
        {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(45)}, {Degrees(55), 6, Degrees(0)}});
    // Three pairs the rig could not take: completion fills them.
    const Dataset train =
        render_dataset(kRoot / "train", train_sampling, {{0, 0}, {3, 2}, {12, 7}});
    const Sampling novel =
        make_ring_sampling("novel", {{Degrees(10), 3, Degrees(17)}, {Degrees(50), 4, Degrees(8)}},
                           {{Degrees(15), 3, Degrees(20)}, {Degrees(45), 3, Degrees(70)}});
    render_dataset(kRoot / "novel", novel, {});

    const fs::path model_path = kRoot / "model.ttex";
    fs::remove(model_path);
    auto r = run_btf(fmt::format("fit --dataset {} --energy 0.95 -o {}", (kRoot / "train").string(),
                                 model_path.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("filled 3 missing samples") != std::string::npos);
    CHECK(r.output.find("over the 228 measured samples") != std::string::npos);
    CHECK(r.output.find("the dataset's images: ") != std::string::npos);
    const TensorTexture model = read_ttex(model_path);
    CHECK(model.stats.missing == 3);

    // The energy criterion keeps ≥ 95 % per mode, so ||D − D̂||² ≤ 2 (1 − 0.95) ||D||²:
    // PSNR ≥ 20 log10(peak / rms(D)) + 10 log10(1 / 0.1) = (peak-to-rms) + 10 dB. (The coins BTF
    // with hard shadows and parallax is far from low-rank at 32²: 95 % already needs ranks ~(15,
    // 9).)
    // The statistics are over the 228 measured samples (the bound holds over the filled
    // tensor; the 3 filled samples' share of its energy is the slack).
    const double values =
        double(model.views.size() * model.lights.size() - 3) * double(model.pixels());
    const double rms = std::sqrt(model.stats.data_energy / values);
    const double bound = 20 * std::log10(model.stats.peak / rms) + 10 * std::log10(1 / 0.1);
    CHECK(model.stats.psnr_db >= bound - 0.1);
    CHECK(model.tucker.view_rank() < int(model.views.size()));  // it did compress

    // Scored on its captured samples, the model stays above the bound less the share of the
    // error that could sit in the 3 filled samples.
    const DatasetTensor train_data = load_dataset_tensor(read_dataset(kRoot / "train"), true);
    const Evaluation self = evaluate_model(model, train_data, &train_data);
    const double captured = double(train.count(SampleStatus::Captured));
    CHECK(self.methods[0].psnr_db >=
          bound - 10 * std::log10(double(train.entries.size()) / captured) - 0.5);

    // Novel directions rendered by the simulator: the model interpolates as well as
    // blending the measured images (its images are blends of near-exact reconstructions) and
    // better than the nearest sample.
    const DatasetTensor novel_data = load_dataset_tensor(read_dataset(kRoot / "novel"), true);
    const Evaluation held = evaluate_model(model, novel_data, &train_data);
    const double tt = held.methods[0].psnr_db, nearest = held.methods[2].psnr_db,
                 blend = held.methods[3].psnr_db;
    CHECK(tt >= blend - 0.5);
    CHECK(tt > nearest);

    r = run_btf(fmt::format("eval --model {} {} --train {} --csv {}", model_path.string(),
                            (kRoot / "novel").string(), (kRoot / "train").string(),
                            (kRoot / "eval.csv").string()));
    REQUIRE(r.status == 0);
    CHECK(r.output.find("tensortexture") != std::string::npos);
    CHECK(r.output.find("pca-") != std::string::npos);
    CHECK(fs::exists(kRoot / "eval.csv"));

    r = run_btf(fmt::format("synth --model {} --view 35,80 --light 20,200 -o {}",
                            model_path.string(), (kRoot / "one.exr").string()));
    REQUIRE(r.status == 0);
    const Image one = read_image(kRoot / "one.exr");
    CHECK(one.width() == model.width);
    r = run_btf(
        fmt::format("synth --model {} --view 35,0 --light 40,0 --frames 3 --orbit both -o {}",
                    model_path.string(), (kRoot / "orbit_###.exr").string()));
    REQUIRE(r.status == 0);
    CHECK(fs::exists(kRoot / "orbit_002.exr"));
    r = run_btf(
        fmt::format("basis --model {} -o {}", model_path.string(), (kRoot / "basis.png").string()));
    REQUIRE(r.status == 0);
    const Image sheet = read_image(kRoot / "basis.png");
    CHECK(sheet.width() > model.width);

    // Bad input: one line, exit 2, nothing written.
    r = run_btf(fmt::format("synth --model {} --view 95,0 --light 0,0 -o {}", model_path.string(),
                            (kRoot / "bad.exr").string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--view: \"95,0\": theta 95 is outside [0, 90] degrees") !=
          std::string::npos);
    CHECK(!fs::exists(kRoot / "bad.exr"));
    r = run_btf(fmt::format("fit --dataset {} --ranks 8,x -o {}", (kRoot / "train").string(),
                            (kRoot / "bad.ttex").string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--ranks: \"8,x\" is not V,L or V,L,P") != std::string::npos);
    // The library says what is wrong in its own terms; the command names the option. The
    // dataset folder is positional (--dataset is the same) and -o is --out.
    r = run_btf(fmt::format("fit {} --ranks 40,8 --out {}", (kRoot / "train").string(),
                            (kRoot / "bad.ttex").string()));
    CHECK(r.status == 2);
    CHECK(r.output == "btf: error: --ranks: ranks (40, 8): view rank 40 exceeds the 21 views\n");
    CHECK(!fs::exists(kRoot / "bad.ttex"));
    r = run_btf(fmt::format("fit {} --energy 1.5 -o {}", (kRoot / "train").string(),
                            (kRoot / "bad.ttex").string()));
    CHECK(r.status == 2);
    CHECK(r.output == "btf: error: --energy: 1.5 is outside (0, 1]\n");
    { std::ofstream(kRoot / "junk.ttex") << "not a model"; }
    r = run_btf(fmt::format("basis --model {} -o {}", (kRoot / "junk.ttex").string(),
                            (kRoot / "junk.png").string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("junk.ttex: not a btfkit TensorTexture model") != std::string::npos);
}

TEST_CASE("btf eval --cross-validate and btf fit --ranks auto on simulated captures") {
    fs::create_directories(kRoot);
    const Sampling sampling = make_ring_sampling(
        "cv",
        {{Degrees(0), 1, Degrees(0)},
         {Degrees(20), 6, Degrees(0)},
         {Degrees(40), 6, Degrees(30)},
         {Degrees(60), 8, Degrees(0)}},
        {{Degrees(0), 1, Degrees(0)}, {Degrees(30), 4, Degrees(45)}, {Degrees(55), 6, Degrees(0)}});
    const fs::path dir = kRoot / "cv";
    render_dataset(dir, sampling, {{3, 2}});
    auto r = test::run_btf(fmt::format(
        "eval --cross-validate {} --folds 3 --ranks-grid '4,2 8,4;12,6'", dir.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("cross-validation: ranks (8, 4) scored (2 of 3)") != std::string::npos);
    CHECK(r.output.find("over 3 folds") != std::string::npos);
    for (const char* row : {"(4, 2)", "(8, 4)", "(12, 6)"})
        CHECK(r.output.find(row) != std::string::npos);
    CHECK(r.output.find("held-out PSNR") != std::string::npos);
    CHECK(r.output.find("the dataset's images: ") != std::string::npos);

    const fs::path model_path = kRoot / "cv_auto.ttex";
    r = run_btf(fmt::format("fit {} --ranks auto --ranks-grid '4,2 8,4 12,6' -o {}", dir.string(),
                            model_path.string()));
    REQUIRE(r.status == 0);
    const size_t at = r.output.find("--ranks auto: (");
    REQUIRE(at != std::string::npos);
    const TensorTexture model = read_ttex(model_path);
    CHECK(r.output.substr(at, 40).find(
              fmt::format("({}, {})", model.tucker.view_rank(), model.tucker.light_rank())) !=
          std::string::npos);
    CHECK(r.output.find("filled 1 missing samples") != std::string::npos);

    // Pixel ranks: a candidate with the pixel mode truncated is fitted and stored as such (a
    // smaller file); --whole-basis keeps the default grid to whole bases.
    const fs::path whole_path = kRoot / "cv_whole.ttex", cut_path = kRoot / "cv_cut.ttex";
    r = run_btf(fmt::format("fit {} --ranks 8,4 -o {}", dir.string(), whole_path.string()));
    REQUIRE(r.status == 0);
    r = run_btf(fmt::format("fit {} --ranks auto --ranks-grid '8,4,8' -o {}", dir.string(),
                            cut_path.string()));
    INFO(r.output);
    REQUIRE(r.status == 0);
    CHECK(r.output.find("--ranks auto: (8, 4, 8),") != std::string::npos);
    CHECK(r.output.find("ranks (8, 4, 8)\n") != std::string::npos);
    const TensorTexture whole = read_ttex(whole_path), cut = read_ttex(cut_path);
    CHECK_FALSE(whole.tucker.pixel_truncated());
    CHECK(cut.tucker.pixel_rank() == 8);
    CHECK(fs::file_size(cut_path) < fs::file_size(whole_path));
    CHECK(cut.stats.rmse > whole.stats.rmse);  // it really dropped something
    r = run_btf(
        fmt::format("eval --cross-validate {} --folds 3 --ranks-grid '8,4 8,4,8'", dir.string()));
    REQUIRE(r.status == 0);
    CHECK(r.output.find("  (8, 4, 8) ") != std::string::npos);
    r = run_btf(
        fmt::format("fit {} --ranks auto --whole-basis -o {}", dir.string(), cut_path.string()));
    REQUIRE(r.status == 0);
    CHECK_FALSE(read_ttex(cut_path).tucker.pixel_truncated());

    // Bad settings: one line naming the option, exit 2.
    r = run_btf(fmt::format("fit {} --ranks auto --ranks-grid 8,4,x -o {}", dir.string(),
                            cut_path.string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--ranks-grid") != std::string::npos);
    r = run_btf(fmt::format("eval --cross-validate {} --folds 1", dir.string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--folds") != std::string::npos);
    r = run_btf(fmt::format("eval --cross-validate {} --ranks-grid 8,x", dir.string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--ranks-grid") != std::string::npos);
    r = run_btf(fmt::format("eval --cross-validate {} --ranks-grid 40,2", dir.string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--ranks-grid") != std::string::npos);
    r = run_btf(fmt::format("fit {} --ranks 4,2 --ranks-grid 4,2 -o {}", dir.string(),
                            model_path.string()));
    CHECK(r.status == 2);
    CHECK(r.output.find("--ranks-grid: needs --ranks auto") != std::string::npos);
}
