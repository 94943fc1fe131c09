#include "fitting/packed_tensor.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "dataset/checksum.h"
#include "dataset/npy_export.h"
#include "fitting/half_float.h"
#include "fitting/ttex.h"

namespace btf {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'B', 'T', 'F', 'P', 'A', 'C', 'K', '\0'};
constexpr uint32_t kVersion = 1;
constexpr size_t kFixedHeader = 8 + 4 + 4 + 4 + 4 + 5 * 4 + 4 * 8;
constexpr uint64_t kAlign = 4096;

size_t round16(size_t n) {
    return (std::max<size_t>(n, 16) + 15) / 16 * 16;
}
size_t value_bytes(PackDtype d) {
    return d == PackDtype::Half ? 2 : 4;
}
uint64_t header_bytes(size_t samples, size_t blocks) {
    return kFixedHeader + samples + 8 * blocks + 8;
}
uint64_t data_offset_for(size_t samples, size_t blocks) {
    return (header_bytes(samples, blocks) + kAlign - 1) / kAlign * kAlign;
}

/// A file descriptor closed on scope exit.
struct Fd {
    int fd = -1;
    explicit Fd(int f) : fd(f) {}
    ~Fd() {
        if (fd >= 0) ::close(fd);
    }
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
};

void pwrite_all(int fd, const void* p, size_t n, uint64_t offset, const fs::path& file) {
    const auto* b = static_cast<const char*>(p);
    while (n > 0) {
        const ssize_t w = ::pwrite(fd, b, n, off_t(offset));
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0)
            throw FileError(file.string(), fmt::format("write failed: {}", std::strerror(errno)),
                            FileProblem::Failed);
        b += w;
        n -= size_t(w);
        offset += uint64_t(w);
    }
}

void pread_all(int fd, void* p, size_t n, uint64_t offset, const fs::path& file) {
    auto* b = static_cast<char*>(p);
    while (n > 0) {
        const ssize_t r = ::pread(fd, b, n, off_t(offset));
        if (r < 0 && errno == EINTR) continue;
        if (r < 0)
            throw FileError(file.string(), fmt::format("read failed: {}", std::strerror(errno)),
                            FileProblem::Unusable);
        if (r == 0) throw InputError(file.string(), "truncated: the data ends early");
        b += r;
        n -= size_t(r);
        offset += uint64_t(r);
    }
}

/// Encodes n values; false when a value was rounded (half float of a float image).
bool encode(const float* in, size_t n, PackDtype dtype, unsigned char* out) {
    if (dtype == PackDtype::Float) {
        std::memcpy(out, in, n * sizeof(float));
        return true;
    }
    return floats_to_halves(in, reinterpret_cast<uint16_t*>(out), n);
}

void decode(const unsigned char* in, size_t n, PackDtype dtype, float* out) {
    if (dtype == PackDtype::Float) {
        std::memcpy(out, in, n * sizeof(float));
        return;
    }
    halves_to_floats(reinterpret_cast<const uint16_t*>(in), out, n);
}

struct Layout {
    int V, L;
    size_t P, block, blocks, run_bytes, block_bytes;
    uint64_t data_offset, total;
};

Layout layout_for(const Dataset& d, size_t block, PackDtype dtype) {
    Layout g;
    g.V = int(d.sampling.views.size());
    g.L = int(d.sampling.lights.size());
    g.P = size_t(d.width) * size_t(d.height) * size_t(d.channels);
    g.block = std::min(round16(block), round16(g.P));
    g.blocks = (g.P + g.block - 1) / g.block;
    g.run_bytes = g.block * value_bytes(dtype);
    g.block_bytes = size_t(g.V) * size_t(g.L) * g.run_bytes;
    g.data_offset = data_offset_for(size_t(g.V) * size_t(g.L), g.blocks);
    g.total = g.data_offset + uint64_t(g.blocks) * g.block_bytes;
    return g;
}

std::string progress_text(uint64_t source, PackDtype dtype, size_t block, size_t batch, bool exact,
                          size_t done) {
    return fmt::format("source={:016x} dtype={} block={} batch={} exact={} done={}\n", source,
                       dtype == PackDtype::Half ? "half" : "float", block, batch, int(exact), done);
}

/// Batches an interrupted pack with these settings finished (0 when there is none).
size_t resumable_batches(const fs::path& partial, const fs::path& progress, uint64_t total,
                         const std::string& expected_prefix) {
    std::error_code ec;
    if (!fs::exists(partial, ec) || !fs::exists(progress, ec)) return 0;
    if (fs::file_size(partial, ec) != total || ec) return 0;
    std::ifstream in(progress);
    std::string line;
    std::getline(in, line);
    if (line.rfind(expected_prefix, 0) != 0) return 0;
    try {
        return size_t(std::stoull(line.substr(expected_prefix.size())));
    } catch (const std::exception&) {
        return 0;
    }
}

void fsync_dir(const fs::path& dir) {
    Fd d(::open(dir.c_str(), O_RDONLY | O_DIRECTORY));
    if (d.fd >= 0) ::fsync(d.fd);
}

}  // namespace

uint64_t pack_source_hash(const Dataset& d) {
    std::string s = fmt::format("{} {} {} {} {}\n", d.sampling.views.size(),
                                d.sampling.lights.size(), d.width, d.height, d.channels);
    for (const DatasetEntry& e : d.entries)
        if (e.status == SampleStatus::Captured)
            s += fmt::format("{} {} {}\n", e.view, e.light, e.checksum);
    return fnv1a64(s);
}

PackReport pack_dataset(const Dataset& d, const PackOptions& o) {
    const auto t0 = std::chrono::steady_clock::now();
    const std::string where = (d.dir / "dataset.yaml").string();
    const Layout g = layout_for(d, o.block, o.dtype);
    if (g.V == 0 || g.L == 0) throw InputError(where, "the sampling has no views or no lights");
    if (d.count(SampleStatus::Captured) == 0) throw InputError(where, "no captured samples");
    const size_t samples = size_t(g.V) * size_t(g.L);
    std::vector<const DatasetEntry*> entry(samples, nullptr);
    for (const DatasetEntry& e : d.entries) {
        if (e.view < 0 || e.view >= g.V || e.light < 0 || e.light >= g.L)
            throw InputError(where, fmt::format("entry (view {}, light {}) is outside the "
                                                "sampling's {} views and {} lights",
                                                e.view, e.light, g.V, g.L));
        if (e.status == SampleStatus::Captured)
            entry[size_t(e.view) * size_t(g.L) + size_t(e.light)] = &e;
    }
    const size_t batch =
        std::clamp<size_t>(o.memory / std::max<size_t>(g.P * sizeof(float), 1), 1, samples);
    const size_t batches = (samples + batch - 1) / batch;
    const uint64_t source = pack_source_hash(d);

    const fs::path final_path = d.dir / kPackedTensorFile;
    const fs::path partial = d.dir / (std::string(kPackedTensorFile) + ".partial");
    const fs::path progress = d.dir / (std::string(kPackedTensorFile) + ".progress");
    // An interrupted pack with the same settings resumes (with whether its batches were exact).
    const auto prefix = [&](bool exact) {
        const std::string t = progress_text(source, o.dtype, g.block, batch, exact, 0);
        return t.substr(0, t.size() - 2);  // up to "done="
    };
    size_t start = std::min(resumable_batches(partial, progress, g.total, prefix(true)), batches);
    std::atomic<bool> exact = true;
    if (start == 0) {
        start = std::min(resumable_batches(partial, progress, g.total, prefix(false)), batches);
        if (start > 0) exact = false;
    }

    Fd fd(::open(partial.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644));
    if (fd.fd < 0)
        throw FileError(partial.string(), fmt::format("cannot create: {}", std::strerror(errno)),
                        FileProblem::Unusable);
    if (start == 0 && (::ftruncate(fd.fd, 0) != 0 || ::ftruncate(fd.fd, off_t(g.total)) != 0))
        throw FileError(partial.string(), fmt::format("cannot size: {}", std::strerror(errno)),
                        FileProblem::Failed);

    PackReport report;
    report.file = final_path;
    report.batches = batches;
    report.batches_resumed = start;
    {
        ProgressBar bar("packing images", samples - std::min(samples, start * batch), o.quiet);
        std::vector<float> images(batch * g.P);
        tbb::enumerable_thread_specific<std::vector<unsigned char>> runs;
        for (size_t k = start; k < batches; ++k) {
            check_cancel(o.cancel, "pack");
            const size_t first = k * batch, count = std::min(batch, samples - first);
            tbb::parallel_for(size_t(0), count, [&](size_t i) {
                check_cancel(o.cancel, "pack");
                float* out = images.data() + i * g.P;
                const DatasetEntry* e = entry[first + i];
                if (!e) {
                    std::fill(out, out + g.P, 0.0f);
                } else {
                    const Image image =
                        o.checksums ? load_checked_sample_image(d, *e) : load_sample_image(d, *e);
                    if (image.width() != d.width || image.height() != d.height ||
                        image.channels() != d.channels)
                        throw InputError(
                            (d.dir / e->file).string(),
                            fmt::format("image is {}x{}x{}, the dataset's are "
                                        "{}x{}x{}",
                                        image.width(), image.height(), image.channels(), d.width,
                                        d.height, d.channels));
                    std::memcpy(out, image.data(), g.P * sizeof(float));
                }
                bar.advance();
            });
            // The transpose: for every block, this batch's runs are one contiguous range.
            tbb::parallel_for(size_t(0), g.blocks, [&](size_t b) {
                std::vector<unsigned char>& buf = runs.local();
                buf.assign(count * g.run_bytes, 0);
                const size_t p0 = b * g.block, len = std::min(g.block, g.P - p0);
                bool all = true;
                for (size_t i = 0; i < count; ++i)
                    all &= encode(images.data() + i * g.P + p0, len, o.dtype,
                                  buf.data() + i * g.run_bytes);
                if (!all) exact = false;
                pwrite_all(fd.fd, buf.data(), buf.size(),
                           g.data_offset + uint64_t(b) * g.block_bytes + first * g.run_bytes,
                           partial);
            });
            if (::fdatasync(fd.fd) != 0)
                throw FileError(partial.string(), "sync failed (disk full?)", FileProblem::Failed);
            write_file_atomically(progress,
                                  progress_text(source, o.dtype, g.block, batch, exact, k + 1));
        }
        bar.finish();
    }
    report.images = 0;
    for (size_t i = start * batch; i < samples; ++i) report.images += entry[i] != nullptr;

    // Header: dimensions, presence, each block's checksum (read back: the page cache holds
    // what was just written), and the header's own checksum.
    std::vector<unsigned char> header(header_bytes(samples, g.blocks), 0);
    unsigned char* h = header.data();
    const auto put = [&h](const auto& v) {
        std::memcpy(h, &v, sizeof v);
        h += sizeof v;
    };
    std::memcpy(h, kMagic, sizeof kMagic);
    h += sizeof kMagic;
    put(kVersion);
    put(uint32_t(o.dtype == PackDtype::Half ? 1 : 0));
    put(uint32_t(exact ? 1 : 0));
    put(uint32_t(0));
    for (int32_t v : {g.V, g.L, d.width, d.height, d.channels}) put(v);
    for (uint64_t v : {uint64_t(g.block), uint64_t(g.blocks), g.data_offset, source}) put(v);
    for (size_t i = 0; i < samples; ++i) *h++ = entry[i] ? 1 : 0;
    std::vector<uint64_t> sums(g.blocks);
    tbb::parallel_for(size_t(0), g.blocks, [&](size_t b) {
        std::vector<unsigned char> block(g.block_bytes);
        pread_all(fd.fd, block.data(), block.size(), g.data_offset + uint64_t(b) * g.block_bytes,
                  partial);
        sums[b] = ttex_checksum(block.data(), block.size());
    });
    std::memcpy(h, sums.data(), sums.size() * 8);
    h += sums.size() * 8;
    const uint64_t hsum = ttex_checksum(header.data(), size_t(h - header.data()));
    put(hsum);
    pwrite_all(fd.fd, header.data(), header.size(), 0, partial);
    if (::fsync(fd.fd) != 0)
        throw FileError(partial.string(), "sync failed (disk full?)", FileProblem::Failed);
    std::error_code ec;
    fs::rename(partial, final_path, ec);
    if (ec)
        throw FileError(final_path.string(), "cannot rename the pack into place: " + ec.message(),
                        FileProblem::Failed);
    fs::remove(progress, ec);
    fsync_dir(d.dir);
    report.bytes = g.total;
    report.exact = exact;
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return report;
}

void write_packed_tensor(const fs::path& file, int views, int lights, int width, int height,
                         int channels, PackDtype dtype, size_t block,
                         const std::function<void(size_t, float*)>& fill) {
    Layout g;
    g.V = views;
    g.L = lights;
    g.P = size_t(width) * size_t(height) * size_t(channels);
    g.block = std::min(round16(block), round16(g.P));
    g.blocks = (g.P + g.block - 1) / g.block;
    g.run_bytes = g.block * value_bytes(dtype);
    const size_t samples = size_t(views) * size_t(lights);
    g.block_bytes = samples * g.run_bytes;
    g.data_offset = data_offset_for(samples, g.blocks);
    AtomicFile out(file);
    Fd fd(::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (fd.fd < 0)
        throw FileError(file.string(), fmt::format("cannot create: {}", std::strerror(errno)),
                        FileProblem::Unusable);
    std::vector<uint64_t> sums(g.blocks);
    tbb::enumerable_thread_specific<std::pair<std::vector<float>, std::vector<unsigned char>>>
        scratch;
    tbb::parallel_for(size_t(0), g.blocks, [&](size_t b) {
        auto& [values, bytes] = scratch.local();
        values.assign(samples * g.block, 0.0f);
        bytes.resize(g.block_bytes);
        fill(b, values.data());
        encode(values.data(), values.size(), dtype, bytes.data());
        sums[b] = ttex_checksum(bytes.data(), bytes.size());
        pwrite_all(fd.fd, bytes.data(), bytes.size(), g.data_offset + uint64_t(b) * g.block_bytes,
                   file);
    });
    std::vector<unsigned char> header(header_bytes(samples, g.blocks), 0);
    unsigned char* h = header.data();
    const auto put = [&h](const auto& v) {
        std::memcpy(h, &v, sizeof v);
        h += sizeof v;
    };
    std::memcpy(h, kMagic, sizeof kMagic);
    h += sizeof kMagic;
    put(kVersion);
    put(uint32_t(dtype == PackDtype::Half ? 1 : 0));
    put(uint32_t(0));
    put(uint32_t(0));
    for (int32_t v : {views, lights, width, height, channels}) put(v);
    for (uint64_t v : {uint64_t(g.block), uint64_t(g.blocks), g.data_offset, uint64_t(0)}) put(v);
    std::memset(h, 1, samples);
    h += samples;
    std::memcpy(h, sums.data(), sums.size() * 8);
    h += sums.size() * 8;
    const uint64_t hsum = ttex_checksum(header.data(), size_t(h - header.data()));
    put(hsum);
    pwrite_all(fd.fd, header.data(), header.size(), 0, file);
    if (::fsync(fd.fd) != 0)
        throw FileError(file.string(), "sync failed (disk full?)", FileProblem::Failed);
    out.commit();
}

PackedTensor::PackedTensor(const fs::path& file) : file_(file) {
    const std::string name = file.string();
    fd_ = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd_ < 0) {
        std::error_code ec;
        if (!fs::exists(file, ec))
            throw FileError(name, "no such packed tensor file", FileProblem::Missing);
        throw FileError(name, fmt::format("cannot open: {}", std::strerror(errno)),
                        FileProblem::Unusable);
    }
    try {
        const off_t end = ::lseek(fd_, 0, SEEK_END);
        const uint64_t size = end > 0 ? uint64_t(end) : 0;
        unsigned char fixed[kFixedHeader];
        if (size < kFixedHeader) throw InputError(name, "truncated: no room for the header");
        pread_all(fd_, fixed, kFixedHeader, 0, file);
        if (std::memcmp(fixed, kMagic, sizeof kMagic) != 0)
            throw InputError(name, "not a btfkit packed tensor (magic missing)");
        const unsigned char* p = fixed + sizeof kMagic;
        const auto get = [&p](auto& v) {
            std::memcpy(&v, p, sizeof v);
            p += sizeof v;
        };
        uint32_t version, dtype, exact, reserved;
        get(version);
        get(dtype);
        get(exact);
        get(reserved);
        exact_ = exact == 1;
        if (version != kVersion)
            throw InputError(name, fmt::format("unsupported packed tensor version {}", version));
        if (dtype > 1) throw InputError(name, fmt::format("unknown dtype {}", dtype));
        dtype_ = dtype == 1 ? PackDtype::Half : PackDtype::Float;
        int32_t dims[5];
        for (int32_t& v : dims) get(v);
        uint64_t block, blocks, offset, source;
        get(block);
        get(blocks);
        get(offset);
        get(source);
        const auto [V, L, W, H, C] = dims;
        if (V <= 0 || L <= 0 || V > (1 << 20) || L > (1 << 20) || W <= 0 || H <= 0 ||
            W > (1 << 16) || H > (1 << 16) || C <= 0 || C > 64)
            throw InputError(name, fmt::format("invalid dimensions {} views, {} lights, {}x{}x{}",
                                               V, L, W, H, C));
        const uint64_t P = uint64_t(W) * uint64_t(H) * uint64_t(C);
        if (block == 0 || block % 16 != 0 || block > (uint64_t(1) << 24) ||
            blocks != (P + block - 1) / block)
            throw InputError(name, fmt::format("invalid block layout: {} blocks of {} values for "
                                               "{} values per image",
                                               blocks, block, P));
        const size_t samples = size_t(V) * size_t(L);
        uint64_t bytes = 0, total = 0;
        if (offset != data_offset_for(samples, blocks) ||
            __builtin_mul_overflow(uint64_t(samples), block * value_bytes(dtype_), &bytes) ||
            __builtin_mul_overflow(bytes, blocks, &total) ||
            __builtin_add_overflow(total, offset, &total) || total != size)
            throw InputError(name, fmt::format("the header's {} views x {} lights of {}x{}x{} "
                                               "need a file of a different size than its {} "
                                               "bytes (truncated or corrupt)",
                                               V, L, W, H, C, size));
        views_ = V;
        lights_ = L;
        width_ = W;
        height_ = H;
        channels_ = C;
        block_ = size_t(block);
        blocks_ = size_t(blocks);
        data_offset_ = offset;
        source_ = source;
        std::vector<unsigned char> rest(samples + 8 * blocks_ + 8);
        pread_all(fd_, rest.data(), rest.size(), kFixedHeader, file);
        present_.assign(rest.begin(), rest.begin() + ptrdiff_t(samples));
        sums_.resize(blocks_);
        std::memcpy(sums_.data(), rest.data() + samples, 8 * blocks_);
        uint64_t stored;
        std::memcpy(&stored, rest.data() + samples + 8 * blocks_, 8);
        std::vector<unsigned char> all(fixed, fixed + kFixedHeader);
        all.insert(all.end(), rest.begin(), rest.end() - 8);
        if (stored != ttex_checksum(all.data(), all.size()))
            throw InputError(name, "header checksum mismatch: the file is corrupt");
        // The fit reads the store front to back, pass after pass: a larger read-ahead window.
        (void)::posix_fadvise(fd_, 0, 0, POSIX_FADV_SEQUENTIAL);
        direct_fd_ = ::open(file.c_str(), O_RDONLY | O_DIRECT | O_CLOEXEC);
    } catch (...) {
        ::close(fd_);
        throw;
    }
}

PackedTensor::~PackedTensor() {
    if (fd_ >= 0) ::close(fd_);
    if (direct_fd_ >= 0) ::close(direct_fd_);
}

size_t PackedTensor::block_bytes() const {
    return size_t(views_) * size_t(lights_) * block_ * value_bytes(dtype_);
}

void PackedTensor::read_raw(size_t first, size_t count, std::vector<unsigned char>& raw) const {
    raw.resize(count * block_bytes());
    pread_all(fd_, raw.data(), raw.size(), data_offset_ + uint64_t(first) * block_bytes(), file_);
}

void PackedTensor::read_blocks(size_t first, size_t count, RawBlocks& raw, bool direct) const {
    const uint64_t offset = data_offset_ + uint64_t(first) * block_bytes();
    const size_t bytes = count * block_bytes();
    if (direct && direct_fd_ >= 0 && direct_ok_.load(std::memory_order_relaxed)) {
        // O_DIRECT moves whole aligned sectors into aligned memory: read the 4 KiB-aligned
        // span around the blocks (the file's end may cut the last sector short).
        constexpr uint64_t kAlign = 4096;
        const uint64_t begin = offset / kAlign * kAlign;
        const uint64_t end = (offset + bytes + kAlign - 1) / kAlign * kAlign;
        const size_t span = size_t(end - begin), need = size_t(offset + bytes - begin);
        if (raw.storage.size() < span + kAlign) raw.storage.resize(span + kAlign);
        auto* base = reinterpret_cast<unsigned char*>(
            (reinterpret_cast<uintptr_t>(raw.storage.data()) + kAlign - 1) / kAlign * kAlign);
        size_t got = 0;
        while (got < need) {
            const ssize_t r = ::pread(direct_fd_, base + got, span - got, off_t(begin + got));
            if (r < 0 && errno == EINTR) continue;
            if (r < 0 && errno == EINVAL && got == 0) break;  // alignment refused: cached reads
            if (r < 0)
                throw FileError(file_.string(),
                                fmt::format("read failed: {}", std::strerror(errno)),
                                FileProblem::Unusable);
            if (r == 0) throw InputError(file_.string(), "truncated: the data ends early");
            got += size_t(r);
        }
        if (got >= need) {
            raw.data = base + (offset - begin);
            raw.size = bytes;
            return;
        }
        direct_ok_.store(false, std::memory_order_relaxed);
    }
    if (raw.storage.size() < bytes) raw.storage.resize(bytes);
    pread_all(fd_, raw.storage.data(), bytes, offset, file_);
    raw.data = raw.storage.data();
    raw.size = bytes;
}

void PackedTensor::drop_cached(size_t first, size_t count) const {
    // Advice only: a kernel that keeps the pages anyway changes the speed, not the result.
    (void)::posix_fadvise(fd_, off_t(data_offset_ + uint64_t(first) * block_bytes()),
                          off_t(uint64_t(count) * block_bytes()), POSIX_FADV_DONTNEED);
}

DataTensor PackedTensor::slab(size_t first, size_t count) const {
    const size_t begin = first * block_, end = std::min(pixels(), (first + count) * block_);
    DataTensor s(views_, lights_, int(end - begin), 1, 1, block_);
    for (int v = 0; v < views_; ++v)
        for (int l = 0; l < lights_; ++l) s.set_present(v, l, present(v, l));
    return s;
}

void PackedTensor::check_block(size_t b, const unsigned char* bytes) const {
    if (ttex_checksum(bytes, block_bytes()) != sums_[b])
        throw InputError(file_.string(),
                         fmt::format("block {} of {} does not match its checksum (damaged): "
                                     "run `btf dataset pack` again",
                                     b, blocks_));
}

void PackedTensor::unpack(size_t first, const unsigned char* raw, size_t bytes,
                          DataTensor& s) const {
    const size_t count = bytes / block_bytes(), run = block_ * value_bytes(dtype_);
    tbb::parallel_for(size_t(0), count, [&](size_t j) {
        const size_t len = s.block_range(j).size();
        const unsigned char* b = raw + j * block_bytes();
        check_block(first + j, b);
        for (int v = 0; v < views_; ++v)
            for (int l = 0; l < lights_; ++l)
                decode(b + (size_t(v) * size_t(lights_) + size_t(l)) * run, len, dtype_,
                       s.run(j, v, l));
    });
}

DataTensor PackedTensor::load(bool quiet) const {
    DataTensor D(views_, lights_, width_, height_, channels_, block_);
    for (int v = 0; v < views_; ++v)
        for (int l = 0; l < lights_; ++l) D.set_present(v, l, present(v, l));
    const size_t chunk = std::max<size_t>(1, (size_t(16) << 20) / block_bytes());
    const size_t chunks = (blocks_ + chunk - 1) / chunk;
    ProgressBar bar("loading the packed tensor", chunks, quiet);
    const size_t run = block_ * value_bytes(dtype_);
    tbb::enumerable_thread_specific<std::vector<unsigned char>> raws;
    tbb::parallel_for(size_t(0), chunks, [&](size_t c) {
        std::vector<unsigned char>& raw = raws.local();
        const size_t first = c * chunk, count = std::min(chunk, blocks_ - first);
        read_raw(first, count, raw);
        for (size_t j = 0; j < count; ++j) {
            const size_t b = first + j, len = D.block_range(b).size();
            const unsigned char* src = raw.data() + j * block_bytes();
            check_block(b, src);
            for (int v = 0; v < views_; ++v)
                for (int l = 0; l < lights_; ++l)
                    decode(src + (size_t(v) * size_t(lights_) + size_t(l)) * run, len, dtype_,
                           D.run(b, v, l));
        }
        bar.advance();
    });
    bar.finish();
    return D;
}

std::vector<size_t> PackedTensor::damaged_blocks() const {
    std::vector<uint8_t> bad(blocks_, 0);
    tbb::enumerable_thread_specific<std::vector<unsigned char>> raws;
    tbb::parallel_for(size_t(0), blocks_, [&](size_t b) {
        std::vector<unsigned char>& raw = raws.local();
        read_raw(b, 1, raw);
        bad[b] = ttex_checksum(raw.data(), raw.size()) != sums_[b];
    });
    std::vector<size_t> out;
    for (size_t b = 0; b < blocks_; ++b)
        if (bad[b]) out.push_back(b);
    return out;
}

std::unique_ptr<PackedTensor> open_current_pack(const Dataset& dataset) {
    const fs::path file = dataset.dir / kPackedTensorFile;
    std::error_code ec;
    if (!fs::exists(file, ec)) return nullptr;
    auto pack = std::make_unique<PackedTensor>(file);
    if (pack->source() != pack_source_hash(dataset))
        throw InputError(file.string(),
                         "stale: the dataset changed since it was packed (run "
                         "`btf dataset pack` again)");
    return pack;
}

PackVerdict verify_pack(const Dataset& dataset) {
    PackVerdict v;
    const fs::path file = dataset.dir / kPackedTensorFile;
    std::error_code ec;
    if (!fs::exists(file, ec)) return v;
    v.exists = true;
    try {
        const std::unique_ptr<PackedTensor> pack = open_current_pack(dataset);
        const std::vector<size_t> bad = pack->damaged_blocks();
        v.ok = bad.empty();
        v.line = bad.empty() ? fmt::format("{}: intact ({} blocks, {} MB)", file.string(),
                                           pack->block_count(), pack->data_bytes() / 1000000)
                             : fmt::format(
                                   "{}: {} of {} blocks damaged (first: block {}); run "
                                   "`btf dataset pack` again",
                                   file.string(), bad.size(), pack->block_count(), bad.front());
    } catch (const Error& e) {
        v.ok = false;
        v.line = e.what();
    }
    return v;
}

void export_pack_npy(const PackedTensor& pack, const fs::path& file, size_t memory) {
    const size_t V = size_t(pack.views()), L = size_t(pack.lights()), P = pack.pixels();
    const std::string header = npy_header(
        "<f4", {V, L, size_t(pack.height()), size_t(pack.width()), size_t(pack.channels())});
    AtomicFile out(file);
    Fd fd(::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644));
    if (fd.fd < 0)
        throw FileError(file.string(), fmt::format("cannot create: {}", std::strerror(errno)),
                        FileProblem::Unusable);
    pwrite_all(fd.fd, header.data(), header.size(), 0, file);
    // Slabs of whole blocks: each image's part of a slab is one contiguous range of the file.
    const size_t per_block = pack.block_bytes() * 3;  // raw + floats
    const size_t chunk = std::clamp<size_t>(memory / per_block, 1, pack.block_count());
    std::vector<unsigned char> raw;
    for (size_t first = 0; first < pack.block_count(); first += chunk) {
        const size_t count = std::min(chunk, pack.block_count() - first);
        pack.read_raw(first, count, raw);
        DataTensor s = pack.slab(first, count);
        pack.unpack(first, raw, s);
        const size_t p0 = first * pack.block_pixels(), n = s.pixels();
        tbb::parallel_for(size_t(0), V * L, [&](size_t i) {
            const int v = int(i / L), l = int(i % L);
            std::vector<float> values(n, std::numeric_limits<float>::quiet_NaN());
            if (pack.present(v, l)) s.get_image(v, l, values.data());
            pwrite_all(fd.fd, values.data(), n * sizeof(float),
                       header.size() + (uint64_t(i) * P + p0) * sizeof(float), file);
        });
    }
    if (::fsync(fd.fd) != 0)
        throw FileError(file.string(), "sync failed (disk full?)", FileProblem::Failed);
    out.commit();
}

}  // namespace btf
