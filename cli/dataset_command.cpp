// btf dataset info|verify|import|export: inspect, check, import and export dataset folders.
#include <fmt/format.h>

#include <memory>

#include "acquisition/bonn_import.h"
#include "acquisition/capture_job.h"
#include "acquisition/capture_session.h"
#include "cli/commands.h"
#include "core/error.h"
#include "dataset/dataset_inspect.h"
#include "dataset/npy_export.h"

namespace btf::cli {

namespace {

struct DatasetOptions {
    std::string dir, source, npy;
    bool deep = false, srgb = false, float_pixels = false;
    std::string name, pixel_format = "half";
};

void run_verify(const DatasetOptions& o, const GlobalOptions& g) {
    Dataset d = read_dataset(o.dir);
    VerifyOptions vo;
    vo.decode_images = o.deep;
    vo.quiet = g.quiet;
    VerifyReport r = verify_dataset(d, vo);
    // A capture's schedule, step by step through the forward kinematics.
    std::vector<std::string> inputs = capture_input_problems(o.dir);
    for (const auto& p : inputs) fmt::print("problem: {}\n", p);
    for (const auto& p : r.problems) fmt::print("problem: {}\n", p);
    for (const auto& s : r.stray_files) fmt::print("stray file (not in the manifest): {}\n", s);
    fmt::print("{} captured files checked, {} bad; {} missing, {} excluded of {} pairs\n",
               r.checked, r.problems.size(), r.missing, r.excluded, d.entries.size());
    if (!inputs.empty())
        throw Error(
            fmt::format("{}: its schedule has {} step(s) that do not point at their "
                        "pairs; plan it again (btf plan) and capture again",
                        o.dir, inputs.size()));
    if (!r.intact())
        throw Error(fmt::format("{}: {} damaged sample files (resume the capture to redo them)",
                                o.dir, r.problems.size()));
    fmt::print("{}\n", r.complete() ? "intact and complete"
                                    : "intact; incomplete (resume the capture to fill it)");
}

}  // namespace

void setup_dataset(CLI::App& app, const GlobalOptions& g) {
    auto opt = std::make_shared<DatasetOptions>();
    CLI::App* ds = app.add_subcommand("dataset", "Inspect, verify, import and export datasets");
    ds->require_subcommand(1);

    CLI::App* info = ds->add_subcommand("info", "Summarise a dataset folder");
    info->add_option("DIR,--dataset", opt->dir, "Dataset folder")->required();
    info->callback([opt] { fmt::print("{}", describe_dataset(read_dataset(opt->dir))); });

    CLI::App* verify = ds->add_subcommand(
        "verify", "Check every captured file against its checksum; exit 1 if any is damaged");
    verify->add_option("DIR,--dataset", opt->dir, "Dataset folder")->required();
    verify->add_flag("--deep", opt->deep, "Also decode every image and check its size");
    verify->callback([opt, &g] { run_verify(*opt, g); });

    CLI::App* imp = ds->add_subcommand(
        "import",
        "Make a dataset from a folder of Bonn-style images (..._tl015_pl000_tv030_pv120.png)");
    imp->add_option("SOURCE", opt->source, "Folder of images")->required();
    imp->add_option("DIR", opt->dir, "New dataset folder (must not exist)")->required();
    imp->add_flag("--srgb", opt->srgb, "Pixels are sRGB-encoded (8-bit JPEG/PNG): linearise");
    imp->add_option("--pixel-format", opt->pixel_format, "half | float EXR")
        ->check(CLI::IsMember({"half", "float"}));
    imp->add_flag("--float", opt->float_pixels, "Same as --pixel-format float");
    imp->add_option("--name", opt->name, "Sampling name (default imported:<folder>)");
    imp->callback([opt, &g] {
        BonnImportOptions io;
        io.sampling_name = opt->name;
        io.srgb = opt->srgb;
        io.format = opt->float_pixels ? PixelFormat::Float
                                      : parse_pixel_format(opt->pixel_format, "--pixel-format");
        io.quiet = g.quiet;
        Dataset d = import_bonn_folder(opt->source, opt->dir, io);
        fmt::print("imported {} images into {} ({} views x {} lights, {} missing)\n",
                   d.count(SampleStatus::Captured), opt->dir, d.sampling.views.size(),
                   d.sampling.lights.size(), d.count(SampleStatus::Missing));
    });

    CLI::App* exp = ds->add_subcommand("export", "Export a dataset as NumPy .npy files");
    exp->add_option("DIR,--dataset", opt->dir, "Dataset folder")->required();
    exp->add_option("-o,--out,--npy", opt->npy,
                    "Output folder for data.npy and the direction tables")
        ->required();
    exp->callback([opt, &g] {
        NpyExportOptions no;
        no.quiet = g.quiet;
        for (const auto& f : export_npy(read_dataset(opt->dir), opt->npy, no))
            fmt::print("wrote {}\n", f.string());
    });
}

}  // namespace btf::cli
