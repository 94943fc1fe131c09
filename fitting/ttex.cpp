#include "fitting/ttex.h"

#include <fmt/format.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <string_view>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"

namespace btf {

static_assert(std::endian::native == std::endian::little,
              "the .ttex reader and writer copy little-endian values directly");

namespace {

constexpr char kMagic[8] = {'B', 'T', 'F', 'T', 'T', 'E', 'X', '\0'};
// Guards against absurd sizes in a corrupt header before anything is allocated.
constexpr int kMaxSamples = 1 << 20;
constexpr int kMaxSide = 1 << 16;

class Writer {
  public:
    template <class T>
    void value(T v) {
        raw(&v, sizeof v);
    }
    void raw(const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        bytes_.insert(bytes_.end(), b, b + n);
    }
    void floats(const float* p, size_t n) { raw(p, n * sizeof(float)); }
    void string(const std::string& s) {
        value(uint32_t(s.size()));
        raw(s.data(), s.size());
    }
    void spectrum(const Eigen::VectorXd& v) {
        value(uint32_t(v.size()));
        raw(v.data(), size_t(v.size()) * sizeof(double));
    }
    std::vector<unsigned char>& bytes() { return bytes_; }

  private:
    std::vector<unsigned char> bytes_;
};

class Reader {
  public:
    Reader(const std::vector<unsigned char>& bytes, size_t end, std::string file)
        : bytes_(bytes), end_(end), file_(std::move(file)) {}

    void need(size_t n, std::string_view what) const {
        if (n > end_ - pos_)
            throw InputError(file_, fmt::format("truncated: {} needs {} bytes at offset {}, "
                                                "only {} remain",
                                                what, n, pos_, end_ - pos_));
    }
    template <class T>
    T value(std::string_view what) {
        need(sizeof(T), what);
        T v;
        std::memcpy(&v, bytes_.data() + pos_, sizeof v);
        pos_ += sizeof v;
        return v;
    }
    void floats(float* out, size_t n, std::string_view what) {
        if (n > (end_ - pos_) / sizeof(float)) need(n * sizeof(float), what);
        std::memcpy(out, bytes_.data() + pos_, n * sizeof(float));
        pos_ += n * sizeof(float);
    }
    std::string string(std::string_view what) {
        const uint32_t n = value<uint32_t>(what);
        need(n, what);
        std::string s(reinterpret_cast<const char*>(bytes_.data() + pos_), n);
        pos_ += n;
        return s;
    }
    Eigen::VectorXd spectrum(std::string_view what, size_t limit) {
        const uint32_t n = value<uint32_t>(what);
        if (n > limit)
            fail(fmt::format("{} has {} values, more than the {} possible", what, n, limit));
        need(size_t(n) * sizeof(double), what);
        Eigen::VectorXd v(n);
        std::memcpy(v.data(), bytes_.data() + pos_, size_t(n) * sizeof(double));
        pos_ += size_t(n) * sizeof(double);
        return v;
    }
    [[noreturn]] void fail(const std::string& what) const { throw InputError(file_, what); }
    size_t pos() const { return pos_; }

  private:
    const std::vector<unsigned char>& bytes_;
    size_t end_, pos_ = 0;
    std::string file_;
};

void matrix_out(Writer& w, const Eigen::MatrixXf& m) {
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
    w.floats(r.data(), size_t(r.size()));
}

Eigen::MatrixXf matrix_in(Reader& r, int rows, int cols, std::string_view what) {
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(rows, cols);
    r.floats(m.data(), size_t(m.size()), what);
    return m;
}

}  // namespace

uint64_t ttex_checksum(const unsigned char* bytes, size_t size) {
    uint64_t h = 0xcbf29ce484222325ULL;
    constexpr uint64_t prime = 0x100000001b3ULL;
    size_t i = 0;
    for (; i + 8 <= size; i += 8) {
        uint64_t w;
        std::memcpy(&w, bytes + i, 8);
        h = (h ^ w) * prime;
    }
    uint64_t tail = 0;
    std::memcpy(&tail, bytes + i, size - i);
    h = (h ^ tail) * prime;
    return (h ^ uint64_t(size)) * prime;
}

void write_ttex(const std::filesystem::path& path, const TensorTexture& m) {
    const TuckerModel& t = m.tucker;
    if (t.pixels != m.pixels() || t.views != int(m.views.size()) ||
        t.lights != int(m.lights.size()))
        throw Error(path.string() + ": model dimensions are inconsistent; not written");
    Writer w;
    w.raw(kMagic, sizeof kMagic);
    w.value(kTtexVersion);
    w.value(int32_t(m.width));
    w.value(int32_t(m.height));
    w.value(int32_t(m.channels));
    w.string(m.channel_layout);
    w.value(int32_t(t.views));
    w.value(int32_t(t.lights));
    w.value(int32_t(t.view_rank()));
    w.value(int32_t(t.light_rank()));
    w.value(int32_t(t.pixel_rank()));
    for (const auto* set : {&m.views, &m.lights})
        for (const Direction& d : *set) {
            w.value(d.theta_deg().value);
            w.value(d.phi_deg().value);
        }
    matrix_out(w, t.U_view);
    matrix_out(w, t.U_light);
    if (t.pixel_truncated()) {
        w.floats(t.U_pixel.data(), t.U_pixel.size());
        matrix_out(w, t.Z);
    } else {
        w.floats(t.basis.data(), t.basis.size());
    }
    w.spectrum(t.spectrum_view);
    w.spectrum(t.spectrum_light);
    w.spectrum(t.spectrum_pixel);
    const FitStatistics& s = m.stats;
    for (double v :
         {s.data_energy, s.residual_energy, s.discarded_energy, s.peak, s.rmse, s.psnr_db})
        w.value(v);
    w.value(uint64_t(s.missing));
    w.value(int32_t(s.completion_iterations));
    w.value(s.completion_change);
    w.value(int32_t(s.hooi_sweeps));
    std::vector<unsigned char>& bytes = w.bytes();
    const uint64_t sum = ttex_checksum(bytes.data(), bytes.size());
    w.value(sum);

    AtomicFile file(path);
    {
        std::ofstream out(file.temp_path(), std::ios::binary | std::ios::trunc);
        out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
        out.flush();
        if (!out)
            throw FileError(path.string(), "cannot write the model file", FileProblem::Failed);
    }
    file.commit();
}

namespace {

/// The whole file, its magic, version and room for the checksum checked.
std::vector<unsigned char> ttex_bytes(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec))
        throw FileError(name, "is a folder, not a model file", FileProblem::Unusable);
    std::ifstream in(path, std::ios::binary | std::ios::ate);
    if (!in) {
        if (!std::filesystem::exists(path))
            throw FileError(name, "no such model file", FileProblem::Missing);
        throw FileError(name, "cannot open the model file", FileProblem::Unusable);
    }
    const std::streamoff size = in.tellg();
    std::vector<unsigned char> bytes(size_t(std::max<std::streamoff>(size, 0)));
    in.seekg(0);
    if (!in.read(reinterpret_cast<char*>(bytes.data()), std::streamsize(bytes.size())))
        throw FileError(name, "cannot read the model file", FileProblem::Unusable);
    if (bytes.size() < sizeof kMagic + 4 || std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0)
        throw InputError(name, "not a btfkit TensorTexture model (.ttex magic missing)");
    uint32_t version;
    std::memcpy(&version, bytes.data() + sizeof kMagic, 4);
    if (version != kTtexVersion)
        throw InputError(name, fmt::format("unsupported .ttex version {} (this btfkit reads "
                                           "version {})",
                                           version, kTtexVersion));
    if (bytes.size() < sizeof kMagic + 4 + 8)
        throw InputError(name, "truncated: no room for the checksum");
    return bytes;
}

struct TtexRanks {
    int views, lights, view, light, pixel;
};

/// Image size, channel layout, sample counts and ranks.
TtexRanks read_dimensions(Reader& r, TensorTexture& m) {
    m.width = r.value<int32_t>("width");
    m.height = r.value<int32_t>("height");
    m.channels = r.value<int32_t>("channels");
    if (m.width <= 0 || m.height <= 0 || m.channels <= 0 || m.width > kMaxSide ||
        m.height > kMaxSide || m.channels > 64)
        r.fail(fmt::format("invalid image size {}x{}x{}", m.width, m.height, m.channels));
    m.channel_layout = r.string("channel layout");
    TtexRanks d;
    d.views = r.value<int32_t>("views");
    d.lights = r.value<int32_t>("lights");
    d.view = r.value<int32_t>("view rank");
    d.light = r.value<int32_t>("light rank");
    d.pixel = r.value<int32_t>("pixel rank");
    const int V = d.views, L = d.lights;
    if (V <= 0 || L <= 0 || V > kMaxSamples || L > kMaxSamples)
        r.fail(fmt::format("invalid sample counts: {} views, {} lights", V, L));
    if (d.view <= 0 || d.view > V || d.light <= 0 || d.light > L || d.pixel < 0 ||
        d.pixel >= d.view * d.light)
        r.fail(fmt::format("invalid ranks ({}, {}, {}) for {} views and {} lights", d.view, d.light,
                           d.pixel, V, L));
    return d;
}

void read_directions(Reader& r, const TtexRanks& d, TensorTexture& m) {
    for (int i = 0; i < d.views + d.lights; ++i) {
        const double theta = r.value<double>("sample directions");
        const double phi = r.value<double>("sample directions");
        if (!std::isfinite(theta) || !std::isfinite(phi) || theta < 0 || theta > 180)
            r.fail(fmt::format("invalid sample direction theta={} phi={}", theta, phi));
        (i < d.views ? m.views : m.lights)
            .push_back(Direction::from_spherical(Degrees(theta), Degrees(phi)));
    }
}

/// Factors, basis (or U_pixel and Z) and spectra.
void read_decomposition(Reader& r, const TtexRanks& d, TuckerModel& t) {
    const int rv = d.view, rl = d.light, rp = d.pixel;
    t.U_view = matrix_in(r, d.views, rv, "U_view");
    t.U_light = matrix_in(r, d.lights, rl, "U_light");
    const size_t images = rp > 0 ? size_t(rp) : size_t(rv) * size_t(rl);
    r.need(images * t.pixels * sizeof(float), rp > 0 ? "U_pixel" : "basis");
    FloatBuffer& pixels = rp > 0 ? t.U_pixel : t.basis;
    pixels = FloatBuffer(images * t.pixels);
    r.floats(pixels.data(), pixels.size(), rp > 0 ? "U_pixel" : "basis");
    if (rp > 0) t.Z = matrix_in(r, rp, rv * rl, "Z");
    t.spectrum_view = r.spectrum("view spectrum", size_t(d.views));
    t.spectrum_light = r.spectrum("light spectrum", size_t(d.lights));
    t.spectrum_pixel = r.spectrum("pixel spectrum", size_t(rv) * size_t(rl));
}

void read_statistics(Reader& r, FitStatistics& s) {
    s.data_energy = r.value<double>("statistics");
    s.residual_energy = r.value<double>("statistics");
    s.discarded_energy = r.value<double>("statistics");
    s.peak = r.value<double>("statistics");
    s.rmse = r.value<double>("statistics");
    s.psnr_db = r.value<double>("statistics");
    s.missing = r.value<uint64_t>("statistics");
    s.completion_iterations = r.value<int32_t>("statistics");
    s.completion_change = r.value<double>("statistics");
    s.hooi_sweeps = r.value<int32_t>("statistics");
}

}  // namespace

TensorTexture read_ttex(const std::filesystem::path& path) {
    const std::vector<unsigned char> bytes = ttex_bytes(path);
    const size_t body = bytes.size() - 8;
    Reader r(bytes, body, path.string());
    r.value<uint64_t>("magic");
    r.value<uint32_t>("version");

    TensorTexture m;
    const TtexRanks d = read_dimensions(r, m);
    read_directions(r, d, m);
    TuckerModel& t = m.tucker;
    t.views = d.views;
    t.lights = d.lights;
    t.pixels = m.pixels();
    read_decomposition(r, d, t);
    read_statistics(r, m.stats);
    if (r.pos() != body)
        r.fail(fmt::format("{} unexpected bytes before the checksum", body - r.pos()));
    uint64_t stored;
    std::memcpy(&stored, bytes.data() + body, 8);
    if (stored != ttex_checksum(bytes.data(), body))
        r.fail("checksum mismatch: the file is corrupt");
    return m;
}

}  // namespace btf
