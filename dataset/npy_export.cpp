#include "dataset/npy_export.h"

#include <fmt/format.h>

#include <bit>
#include <fstream>
#include <limits>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"

namespace btf {

namespace fs = std::filesystem;

static_assert(std::endian::native == std::endian::little, "npy export writes little-endian");

std::string npy_header(const std::string& descr, const std::vector<size_t>& shape) {
    std::string dims;
    for (size_t n : shape) dims += fmt::format("{}, ", n);
    if (shape.size() > 1)
        dims.resize(dims.size() - 2);  // (3,) keeps its comma, (3, 4) not
    else if (!shape.empty())
        dims.pop_back();
    std::string dict =
        fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}), }}", descr, dims);
    size_t unpadded = 10 + dict.size() + 1;  // magic(6) version(2) length(2) dict '\n'
    dict.append((64 - unpadded % 64) % 64, ' ');
    dict += '\n';
    std::string out = "\x93NUMPY";
    out += char(1);
    out += char(0);
    out += char(dict.size() & 0xff);
    out += char((dict.size() >> 8) & 0xff);
    return out + dict;
}

namespace {

/// An .npy file being written under a temporary name.
class NpyWriter {
  public:
    NpyWriter(const fs::path& path, const std::string& descr, const std::vector<size_t>& shape)
        : file_(path), out_(file_.temp_path(), std::ios::binary) {
        if (!out_) throw Error(fmt::format("{}: cannot open for writing", path.string()));
        write(npy_header(descr, shape));
    }
    void write(const void* data, size_t bytes) {
        out_.write(static_cast<const char*>(data), std::streamsize(bytes));
        if (!out_) throw Error(fmt::format("{}: write failed (disk full?)", file_.path().string()));
    }
    void write(const std::string& s) { write(s.data(), s.size()); }
    void commit() {
        out_.close();
        if (!out_) throw Error(fmt::format("{}: write failed (disk full?)", file_.path().string()));
        file_.commit();
    }

  private:
    AtomicFile file_;
    std::ofstream out_;
};

std::vector<double> angle_table(const std::vector<SampleDirection>& dirs) {
    std::vector<double> out;
    for (const auto& d : dirs) {
        out.push_back(d.direction.theta_deg().value);
        out.push_back(d.direction.phi_deg().value);
    }
    return out;
}

}  // namespace

void write_npy(const fs::path& path, const std::string& descr, const std::vector<size_t>& shape,
               const void* data, size_t bytes) {
    NpyWriter w(path, descr, shape);
    w.write(data, bytes);
    w.commit();
}

std::vector<fs::path> export_npy(const Dataset& d, const fs::path& out_dir,
                                 const NpyExportOptions& options) {
    std::error_code ec;
    fs::create_directories(out_dir, ec);
    if (ec)
        throw Error(fmt::format("{}: cannot create folder: {}", out_dir.string(), ec.message()));
    size_t nv = d.sampling.views.size(), nl = d.sampling.lights.size();
    std::vector<fs::path> written;

    std::vector<int8_t> status(nv * nl);
    std::vector<double> achieved(nv * nl * 4);
    for (const auto& e : d.entries) {
        size_t i = size_t(e.view) * nl + size_t(e.light);
        status[i] = int8_t(e.status == SampleStatus::Captured  ? 0
                           : e.status == SampleStatus::Missing ? 1
                                                               : 2);
        double* a = &achieved[i * 4];
        a[0] = e.view_achieved.theta_deg().value;
        a[1] = e.view_achieved.phi_deg().value;
        a[2] = e.light_achieved.theta_deg().value;
        a[3] = e.light_achieved.phi_deg().value;
    }

    if (options.write_data) {
        options.write_data(out_dir / "data.npy");
        written.push_back(out_dir / "data.npy");
    } else {
        fs::path path = out_dir / "data.npy";
        size_t pixels = size_t(d.width) * size_t(d.height) * size_t(d.channels);
        NpyWriter w(path, "<f4", {nv, nl, size_t(d.height), size_t(d.width), size_t(d.channels)});
        std::vector<float> nan(pixels, std::numeric_limits<float>::quiet_NaN());
        ProgressBar bar("export", nv * nl, options.quiet);
        for (int v = 0; v < int(nv); ++v) {
            for (int l = 0; l < int(nl); ++l) {
                const DatasetEntry* e = d.find(v, l);
                if (e && e->status == SampleStatus::Captured) {
                    Image img = load_sample_image(d, *e);
                    w.write(img.data(), pixels * sizeof(float));
                } else {
                    w.write(nan.data(), pixels * sizeof(float));
                }
                bar.advance();
            }
        }
        bar.finish();
        w.commit();
        written.push_back(path);
    }
    auto table = [&](const char* name, const std::string& descr, std::vector<size_t> shape,
                     const void* data, size_t bytes) {
        write_npy(out_dir / name, descr, shape, data, bytes);
        written.push_back(out_dir / name);
    };
    table("status.npy", "|i1", {nv, nl}, status.data(), status.size());
    std::vector<double> views = angle_table(d.sampling.views);
    std::vector<double> lights = angle_table(d.sampling.lights);
    table("view_directions.npy", "<f8", {nv, 2}, views.data(), views.size() * sizeof(double));
    table("light_directions.npy", "<f8", {nl, 2}, lights.data(), lights.size() * sizeof(double));
    table("achieved_directions.npy", "<f8", {nv, nl, 4}, achieved.data(),
          achieved.size() * sizeof(double));
    return written;
}

}  // namespace btf
