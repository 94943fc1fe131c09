// btf dataset info|verify|import|export|pack: inspect, check, import, export and pack dataset
// folders.
#include <fmt/format.h>

#include <algorithm>

#include <memory>

#include "acquisition/bonn_import.h"
#include "acquisition/capture_job.h"
#include "acquisition/capture_session.h"
#include "cli/byte_size.h"
#include "cli/commands.h"
#include "core/error.h"
#include "dataset/dataset_inspect.h"
#include "dataset/image_check.h"
#include "dataset/npy_export.h"
#include "fitting/packed_tensor.h"

namespace btf::cli {

namespace {

struct DatasetOptions {
    std::string dir, source, npy;
    bool deep = false, srgb = false, float_pixels = false, no_verify = false;
    std::string name, pixel_format = "half";
    std::string pack_dtype = "half", pack_memory = "1G";
};

void run_pack(const DatasetOptions& o, const GlobalOptions& g) {
    const Dataset d = read_dataset(o.dir);
    // The pack is what fits read from then on (checked block by block as they read it): the
    // images it is made from are checked against the manifest, the manifest's own entries
    // first and each file's bytes as the pack reads them (once). A file that differs stops
    // the pack (its finished batches kept for a resume); the whole check then names them all.
    if (o.no_verify)
        fmt::print(stderr, "btf dataset pack: image checksums not checked (--no-verify)\n");
    else
        require_intact_images(d, g.quiet, "--no-verify", false);
    PackOptions po;
    po.dtype = o.pack_dtype == "float" ? PackDtype::Float : PackDtype::Half;
    po.memory = parse_byte_size("--memory", o.pack_memory);
    po.checksums = !o.no_verify;
    po.quiet = g.quiet;
    PackReport r;
    try {
        r = pack_dataset(d, po);
    } catch (const ChecksumMismatch&) {
        require_intact_images(d, true, "--no-verify");
        throw;  // changed back meanwhile: the pack's own message
    }
    if (!r.exact)
        fmt::print(stderr,
                   "note: the images hold float values that half float rounds (relative "
                   "error <= 2^-11); --dtype float keeps them exactly\n");
    fmt::print("packed {} images into {} ({}, {} as {}) in {:.2f} s{}\n", r.images, r.file.string(),
               byte_size_text(double(r.bytes)), fmt::format("{} batches", r.batches), o.pack_dtype,
               r.seconds,
               r.batches_resumed
                   ? fmt::format("; resumed after {} finished batches", r.batches_resumed)
                   : std::string());
}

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
    for (const auto& s : r.stray_files)
        if (std::find(r.stale_temporaries.begin(), r.stale_temporaries.end(), s) ==
            r.stale_temporaries.end())
            fmt::print("stray file (not in the manifest): {}\n", s);
    for (const auto& s : r.stale_temporaries)
        fmt::print(
            "stale temporary (its writer is gone; removed when a capture opens the folder): "
            "{}\n",
            s);
    fmt::print("{} captured files checked, {} bad; {} missing, {} excluded of {} pairs\n",
               r.checked, r.problems.size(), r.missing, r.excluded, d.entries.size());
    if (const DirectionDeviation& dev = r.deviation; dev.samples)
        fmt::print(
            "achieved vs nominal directions: camera mean {:.3f} max {:.3f} deg, light mean "
            "{:.3f} max {:.3f} deg\n",
            dev.mean_view_deg, dev.max_view_deg, dev.mean_light_deg, dev.max_light_deg);
    for (const auto& w : r.warnings) fmt::print("warning: {}\n", w);
    if (!inputs.empty())
        throw Error(
            fmt::format("{}: its schedule has {} step(s) that do not point at their "
                        "pairs; plan it again (btf plan) and capture again",
                        o.dir, inputs.size()));
    if (!r.intact())
        throw Error(fmt::format("{}: {} damaged sample files (resume the capture to redo them)",
                                o.dir, r.problems.size()));
    const PackVerdict pack = verify_pack(d);
    if (pack.exists) fmt::print("packed tensor: {}\n", pack.line);
    if (!pack.ok)
        throw Error(
            fmt::format("{}: the packed tensor is stale or damaged (run btf dataset pack "
                        "again)",
                        o.dir));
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
        "verify",
        "Check every captured file against its checksum, and the packed tensor (if any) "
        "block by block; exit 1 if any is damaged. Also prints how far the achieved "
        "directions are from the nominal ones (mean/max) and warns past 1 deg: the fit "
        "places every sample on the sampling grid");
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

    CLI::App* pk = ds->add_subcommand(
        "pack",
        "Write the dataset's tensor once as DIR/tensor.pack in the order the fit reads it "
        "(pixel blocks x views x lights), so that btf fit reads one file instead of decoding "
        "every image and can stream tensors larger than memory; resumes an interrupted pack");
    pk->add_option("DIR,--dataset", opt->dir, "Dataset folder")->required();
    pk->add_option("--dtype", opt->pack_dtype,
                   "half (16-bit float: exact for half-float EXR images) or float")
        ->capture_default_str()
        ->check(CLI::IsMember({"half", "float"}));
    pk->add_option("--memory", opt->pack_memory,
                   "Decoded images held at once (the transpose's batch), e.g. 1G")
        ->capture_default_str();
    pk->add_flag("--no-verify", opt->no_verify,
                 "Pack the images without checking their checksums against the manifest");
    pk->callback([opt, &g] { run_pack(*opt, g); });

    CLI::App* exp = ds->add_subcommand("export", "Export a dataset as NumPy .npy files");
    exp->add_option("DIR,--dataset", opt->dir, "Dataset folder")->required();
    exp->add_option("-o,--out,--npy", opt->npy,
                    "Output folder for data.npy and the direction tables")
        ->required();
    exp->callback([opt, &g] {
        NpyExportOptions no;
        no.quiet = g.quiet;
        const Dataset d = read_dataset(opt->dir);
        // A current packed tensor is read instead of decoding every image.
        std::unique_ptr<PackedTensor> pack;
        try {
            pack = open_current_pack(d);
        } catch (const InputError& e) {
            if (!g.quiet) fmt::print(stderr, "note: {}; reading the images instead\n", e.what());
        }
        if (pack && pack->exact())
            no.write_data = [&pack](const std::filesystem::path& file) {
                export_pack_npy(*pack, file);
            };
        for (const auto& f : export_npy(d, opt->npy, no)) fmt::print("wrote {}\n", f.string());
    });
}

}  // namespace btf::cli
