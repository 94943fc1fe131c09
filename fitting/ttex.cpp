#include "fitting/ttex.h"

#include <fmt/format.h>

#include <Eigen/Core>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string_view>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "fitting/half_float.h"

namespace btf {

static_assert(std::endian::native == std::endian::little,
              "the .ttex reader and writer copy little-endian values directly");

namespace {

constexpr char kMagic[8] = {'B', 'T', 'F', 'T', 'T', 'E', 'X', '\0'};
// Guards against absurd sizes in a corrupt header before anything is allocated.
constexpr int kMaxSamples = 1 << 20;
constexpr int kMaxSide = 1 << 16;
constexpr uint32_t kDtypeFloat = 0, kDtypeHalf = 1;
// Values converted per step when streaming half floats (bounded scratch memory).
constexpr size_t kChunk = size_t(1) << 16;
// Bytes after the spectra: six f64 statistics, u64 missing, i32, f64, i32; then the checksum.
constexpr size_t kStatisticsBytes = 6 * 8 + 8 + 4 + 8 + 4;

/// The format's checksum, fed in pieces of any size: FNV-1a over 8-byte little-endian
/// words (the tail zero-padded), then over the length.
class Fnv64Words {
  public:
    void update(const void* p, size_t n) {
        const auto* b = static_cast<const unsigned char*>(p);
        total_ += n;
        if (carried_ > 0) {
            const size_t take = std::min(n, 8 - carried_);
            std::memcpy(carry_ + carried_, b, take);
            carried_ += take;
            b += take;
            n -= take;
            if (carried_ < 8) return;
            word(carry_);
            carried_ = 0;
        }
        for (; n >= 8; b += 8, n -= 8) word(b);
        if (n > 0) std::memcpy(carry_, b, n);
        carried_ = n;
    }
    uint64_t finish() const {
        uint64_t h = h_, tail = 0;
        if (carried_ > 0) std::memcpy(&tail, carry_, carried_);
        h = (h ^ tail) * kPrime;
        return (h ^ uint64_t(total_)) * kPrime;
    }

  private:
    static constexpr uint64_t kPrime = 0x100000001b3ULL;
    void word(const unsigned char* b) {
        uint64_t w;
        std::memcpy(&w, b, 8);
        h_ = (h_ ^ w) * kPrime;
    }
    uint64_t h_ = 0xcbf29ce484222325ULL;
    unsigned char carry_[8] = {};
    size_t carried_ = 0, total_ = 0;
};

/// Streams the file's bytes into the temporary file, hashing them on the way.
class Writer {
  public:
    Writer(const std::filesystem::path& temp, std::string file)
        : out_(temp, std::ios::binary | std::ios::trunc), file_(std::move(file)) {
        if (!out_) throw FileError(file_, "cannot write the model file", FileProblem::Failed);
    }
    template <class T>
    void value(T v) {
        raw(&v, sizeof v);
    }
    void raw(const void* p, size_t n) {
        hash_.update(p, n);
        out_.write(static_cast<const char*>(p), std::streamsize(n));
    }
    void floats(const float* p, size_t n) { raw(p, n * sizeof(float)); }
    void pixels(const float* p, size_t n, TtexStorage storage) {
        if (storage == TtexStorage::Float) return floats(p, n);
        std::vector<uint16_t> h(std::min(n, kChunk));
        for (size_t i = 0; i < n; i += kChunk) {
            const size_t m = std::min(kChunk, n - i);
            floats_to_halves(p + i, h.data(), m);
            raw(h.data(), m * sizeof(uint16_t));
        }
    }
    void string(const std::string& s) {
        value(uint32_t(s.size()));
        raw(s.data(), s.size());
    }
    void spectrum(const Eigen::VectorXd& v) {
        value(uint32_t(v.size()));
        if (v.size() > 0) raw(v.data(), size_t(v.size()) * sizeof(double));
    }
    /// Appends the checksum and flushes; a failed write is a FileError.
    void finish() {
        const uint64_t sum = hash_.finish();
        out_.write(reinterpret_cast<const char*>(&sum), sizeof sum);
        out_.flush();
        if (!out_)
            throw FileError(file_, "cannot write the model file (disk full?)", FileProblem::Failed);
    }

  private:
    std::ofstream out_;
    std::string file_;
    Fnv64Words hash_;
};

/// Streams the file's body (everything before the checksum), hashing what it reads; every
/// read is checked against the bytes that remain first.
class Reader {
  public:
    Reader(std::ifstream& in, size_t body, size_t pos, std::string file)
        : in_(in), body_(body), pos_(pos), file_(std::move(file)) {}

    size_t remaining() const { return body_ - pos_; }
    void need(size_t n, std::string_view what) const {
        if (n > remaining())
            fail(fmt::format("truncated: {} needs {} bytes at offset {}, only {} remain", what, n,
                             pos_, remaining()));
    }
    void raw(void* out, size_t n, std::string_view what) {
        need(n, what);
        if (n == 0) return;
        if (!in_.read(static_cast<char*>(out), std::streamsize(n)))
            throw FileError(file_, "cannot read the model file", FileProblem::Unusable);
        hash_.update(out, n);
        pos_ += n;
    }
    template <class T>
    T value(std::string_view what) {
        T v;
        raw(&v, sizeof v, what);
        return v;
    }
    void hash_prefix(const void* p, size_t n) { hash_.update(p, n); }
    void floats(float* out, size_t n, std::string_view what) {
        if (n > remaining() / sizeof(float)) need(n * sizeof(float), what);
        raw(out, n * sizeof(float), what);
    }
    void pixels(float* out, size_t n, uint32_t dtype, std::string_view what) {
        if (dtype == kDtypeFloat) return floats(out, n, what);
        if (n > remaining() / sizeof(uint16_t)) need(n * sizeof(uint16_t), what);
        std::vector<uint16_t> h(std::min(n, kChunk));
        for (size_t i = 0; i < n; i += kChunk) {
            const size_t m = std::min(kChunk, n - i);
            raw(h.data(), m * sizeof(uint16_t), what);
            halves_to_floats(h.data(), out + i, m);
        }
    }
    std::string string(std::string_view what) {
        const uint32_t n = value<uint32_t>(what);
        need(n, what);
        std::string s(n, '\0');
        raw(s.data(), n, what);
        return s;
    }
    Eigen::VectorXd spectrum(std::string_view what, size_t limit) {
        const uint32_t n = value<uint32_t>(what);
        if (n > limit)
            fail(fmt::format("{} has {} values, more than the {} possible", what, n, limit));
        need(size_t(n) * sizeof(double), what);
        Eigen::VectorXd v(n);
        if (n > 0) raw(v.data(), size_t(n) * sizeof(double), what);
        return v;
    }
    [[noreturn]] void fail(const std::string& what) const { throw InputError(file_, what); }
    size_t pos() const { return pos_; }
    uint64_t checksum() const { return hash_.finish(); }
    const std::string& file() const { return file_; }

  private:
    std::ifstream& in_;
    size_t body_, pos_;
    std::string file_;
    Fnv64Words hash_;
};

void matrix_out(Writer& w, const Eigen::MatrixXf& m) {
    const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> r = m;
    w.floats(r.data(), size_t(r.size()));
}

Eigen::MatrixXf matrix_in(Reader& r, int rows, int cols, std::string_view what) {
    r.need(size_t(rows) * size_t(cols) * sizeof(float), what);
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> m(rows, cols);
    r.floats(m.data(), size_t(m.size()), what);
    return m;
}

/// Whether every value fits half float's finite range.
bool fits_half(const FloatBuffer& b) {
    for (float v : b)
        if (!(std::fabs(v) <= 65504.0f)) return false;
    return true;
}

}  // namespace

const char* ttex_storage_name(TtexStorage storage) {
    return storage == TtexStorage::Half ? "half" : "float";
}

uint64_t ttex_checksum(const unsigned char* bytes, size_t size) {
    Fnv64Words h;
    h.update(bytes, size);
    return h.finish();
}

TtexStorage write_ttex(const std::filesystem::path& path, const TensorTexture& m,
                       TtexStorage storage) {
    const TuckerModel& t = m.tucker;
    if (t.pixels != m.pixels() || t.views != int(m.views.size()) ||
        t.lights != int(m.lights.size()))
        throw Error(path.string() + ": model dimensions are inconsistent; not written");
    const FloatBuffer& images = t.pixel_truncated() ? t.U_pixel : t.basis;
    if (storage == TtexStorage::Half && !fits_half(images)) storage = TtexStorage::Float;

    AtomicFile file(path);
    {
        Writer w(file.temp_path(), path.string());
        w.raw(kMagic, sizeof kMagic);
        w.value(kTtexVersion);
        w.value(storage == TtexStorage::Half ? kDtypeHalf : kDtypeFloat);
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
        w.pixels(images.data(), images.size(), storage);
        if (t.pixel_truncated()) matrix_out(w, t.Z);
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
        w.finish();
    }
    file.commit();
    return storage;
}

namespace {

struct TtexRanks {
    int views, lights, view, light, pixel;
};

/// a·b, or nothing when it overflows.
std::optional<size_t> product(std::initializer_list<size_t> factors) {
    size_t p = 1;
    for (size_t f : factors)
        if (__builtin_mul_overflow(p, f, &p)) return std::nullopt;
    return p;
}

/// Image size, channel layout, sample counts and ranks; then the bytes they need checked
/// against the file's size, before anything is allocated for them.
TtexRanks read_dimensions(Reader& r, TensorTexture& m, uint32_t dtype) {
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
    const size_t M = size_t(d.view) * size_t(d.light);  // both <= 2^20 once checked
    if (d.view <= 0 || d.view > V || d.light <= 0 || d.light > L || d.pixel < 0 ||
        size_t(d.pixel) >= M)
        r.fail(fmt::format("invalid ranks ({}, {}, {}) for {} views and {} lights", d.view, d.light,
                           d.pixel, V, L));
    const size_t images = d.pixel > 0 ? size_t(d.pixel) : M;
    const size_t value_bytes = dtype == kDtypeHalf ? 2 : 4;
    const std::optional<size_t> pixel_bytes = product({images, m.pixels(), value_bytes});
    const std::optional<size_t> z_bytes = product({size_t(d.pixel), M, 4});
    const size_t fixed = 16 * (size_t(V) + size_t(L)) +
                         4 * (size_t(V) * size_t(d.view) + size_t(L) * size_t(d.light)) + 3 * 4 +
                         kStatisticsBytes;
    size_t least = 0;
    if (!pixel_bytes || !z_bytes || __builtin_add_overflow(fixed, *pixel_bytes, &least) ||
        __builtin_add_overflow(least, *z_bytes, &least) || least > r.remaining())
        r.fail(fmt::format(
            "the header claims {} views, {} lights, ranks ({}, {}, {}) of {}x{}x{} "
            "images, which need more bytes than the file's {} after the header "
            "(truncated or corrupt)",
            V, L, d.view, d.light, d.pixel, m.width, m.height, m.channels, r.remaining()));
    return d;
}

void read_directions(Reader& r, const TtexRanks& d, TensorTexture& m) {
    m.views.reserve(size_t(d.views));
    m.lights.reserve(size_t(d.lights));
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
void read_decomposition(Reader& r, const TtexRanks& d, uint32_t dtype, TuckerModel& t) {
    const int rv = d.view, rl = d.light, rp = d.pixel;
    t.U_view = matrix_in(r, d.views, rv, "U_view");
    t.U_light = matrix_in(r, d.lights, rl, "U_light");
    const size_t images = rp > 0 ? size_t(rp) : size_t(rv) * size_t(rl);
    const char* what = rp > 0 ? "U_pixel" : "basis";
    r.need(images * t.pixels * (dtype == kDtypeHalf ? 2 : 4), what);
    FloatBuffer& pixels = rp > 0 ? t.U_pixel : t.basis;
    pixels = FloatBuffer(images * t.pixels, FloatBuffer::uninitialized);
    r.pixels(pixels.data(), pixels.size(), dtype, what);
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
    const size_t size = size_t(std::max<std::streamoff>(in.tellg(), 0));
    in.seekg(0);
    unsigned char head[sizeof kMagic + 8] = {};
    const size_t got = std::min(size, sizeof head);
    if (!in.read(reinterpret_cast<char*>(head), std::streamsize(got)))
        throw FileError(name, "cannot read the model file", FileProblem::Unusable);
    if (size < sizeof kMagic + 4 || std::memcmp(head, kMagic, sizeof kMagic) != 0)
        throw InputError(name, "not a btfkit TensorTexture model (.ttex magic missing)");
    uint32_t version;
    std::memcpy(&version, head + sizeof kMagic, 4);
    if (version != 1 && version != kTtexVersion)
        throw InputError(name, fmt::format("unsupported .ttex version {} (this btfkit reads "
                                           "versions 1 and {})",
                                           version, kTtexVersion));
    const size_t prefix = version == 1 ? sizeof kMagic + 4 : sizeof kMagic + 8;
    if (size < prefix + 8) throw InputError(name, "truncated: no room for the checksum");
    uint32_t dtype = kDtypeFloat;
    if (version >= 2) {
        std::memcpy(&dtype, head + sizeof kMagic + 4, 4);
        if (dtype != kDtypeFloat && dtype != kDtypeHalf)
            throw InputError(name, fmt::format("unknown pixel dtype {} (0 = float32, 1 = "
                                               "float16)",
                                               dtype));
    }
    const size_t body = size - 8;
    in.seekg(std::streamoff(prefix));
    Reader r(in, body, prefix, name);
    r.hash_prefix(head, prefix);

    TensorTexture m;
    const TtexRanks d = read_dimensions(r, m, dtype);
    read_directions(r, d, m);
    TuckerModel& t = m.tucker;
    t.views = d.views;
    t.lights = d.lights;
    t.pixels = m.pixels();
    read_decomposition(r, d, dtype, t);
    read_statistics(r, m.stats);
    if (r.pos() != body)
        r.fail(fmt::format("{} unexpected bytes before the checksum", body - r.pos()));
    uint64_t stored;
    if (!in.read(reinterpret_cast<char*>(&stored), 8))
        throw FileError(name, "cannot read the model file", FileProblem::Unusable);
    if (stored != r.checksum()) r.fail("checksum mismatch: the file is corrupt");
    return m;
}

}  // namespace btf
