#include "core/image.h"

#include <fmt/format.h>
#include <unistd.h>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <memory>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/exr_header_check.h"
#include "core/srgb.h"

namespace btf {

namespace OIIO = OIIO_NAMESPACE;

Image::Image(int width, int height, int channels, float fill)
    : width_(width), height_(height), channels_(channels) {
    if (width <= 0 || height <= 0 || channels <= 0)
        throw Error(fmt::format("invalid image size {}x{}x{}", width, height, channels),
                    ErrorKind::Input);
    data_.assign(size_t(width) * size_t(height) * size_t(channels), fill);
}

std::string image_size_problem(int64_t width, int64_t height, int64_t channels) {
    if (width <= 0 || height <= 0 || channels <= 0)
        return fmt::format("image size {} x {} x {} has no pixels", width, height, channels);
    if (width > kMaxImageSide || height > kMaxImageSide || width * height > kMaxImagePixels ||
        channels > kMaxImageChannels)
        return fmt::format(
            "image size {} x {} x {} is larger than btfkit reads (at most {} a side, {} "
            "pixels, {} channels)",
            width, height, channels, kMaxImageSide, kMaxImagePixels, kMaxImageChannels);
    return {};
}

namespace {

/// An OpenEXR file's header framing against the file's size (core/exr_header_check.h),
/// before OpenEXR allocates what it claims.
void check_openexr_header(const std::filesystem::path& path) {
    std::ifstream file(path, std::ios::binary);
    if (!file) return;  // OpenImageIO says why
    std::vector<uint8_t> head(1 << 20);
    file.read(reinterpret_cast<char*>(head.data()), std::streamsize(head.size()));
    head.resize(size_t(file.gcount()));
    if (!is_openexr(head.data(), head.size())) return;
    std::error_code ec;
    const uint64_t file_size = std::filesystem::file_size(path, ec);
    if (ec) return;
    const std::string problem = openexr_header_problem(head.data(), head.size(), file_size);
    if (!problem.empty()) throw InputError(path.string(), "cannot read image: " + problem);
}

/// Opens the file and checks the header's size before anything allocates for its pixels.
std::unique_ptr<OIIO::ImageInput> open_checked(const std::filesystem::path& path) {
    check_openexr_header(path);
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) {
        std::string why = OIIO::geterror();
        if (!std::filesystem::exists(path))
            throw FileError(path.string(), "cannot read image: no such file", FileProblem::Missing);
        throw InputError(path.string(), "cannot read image: " + why);
    }
    const OIIO::ImageSpec& spec = in->spec();
    const std::string problem = image_size_problem(spec.width, spec.height, spec.nchannels);
    if (!problem.empty()) throw InputError(path.string(), problem);
    return in;
}

}  // namespace

ImageInfo read_image_info(const std::filesystem::path& path) {
    auto in = open_checked(path);
    const OIIO::ImageSpec& spec = in->spec();
    ImageInfo info{spec.width, spec.height, spec.nchannels};
    in->close();
    return info;
}

namespace {

/// The pixels (and attributes) of an opened image.
Image read_opened(OIIO::ImageInput& in, const std::filesystem::path& path,
                  ImageAttributes* attributes) {
    const OIIO::ImageSpec& spec = in.spec();
    Image image(spec.width, spec.height, spec.nchannels);
    if (!in.read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.data()))
        throw InputError(path.string(), "cannot read pixels: " + in.geterror());
    if (attributes) {
        for (const auto& p : spec.extra_attribs) {
            std::string name = p.name().string();
            if (p.type() == OIIO::TypeDesc::INT)
                (*attributes)[name] = p.get<int>();
            else if (p.type() == OIIO::TypeDesc::FLOAT)
                (*attributes)[name] = double(p.get<float>());
            else if (p.type() == OIIO::TypeDesc::DOUBLE)
                (*attributes)[name] = p.get<double>();
            else if (p.type() == OIIO::TypeDesc::STRING)
                (*attributes)[name] = std::string(p.get<OIIO::ustring>().string());
        }
    }
    in.close();
    return image;
}

}  // namespace

Image read_image(const std::filesystem::path& path, ImageAttributes* attributes) {
    auto in = open_checked(path);
    return read_opened(*in, path, attributes);
}

Image read_image_bytes(const std::filesystem::path& path, std::string_view bytes) {
    const auto* head = reinterpret_cast<const uint8_t*>(bytes.data());
    if (is_openexr(head, bytes.size())) {
        const std::string problem = openexr_header_problem(head, bytes.size(), bytes.size());
        if (!problem.empty()) throw InputError(path.string(), "cannot read image: " + problem);
    }
    // The format's reader by the name's extension; one that cannot read from memory reads
    // the file itself.
    auto probe = OIIO::ImageInput::create(path.string());
    if (!probe || !probe->supports("ioproxy")) return read_image(path);
    probe.reset();
    OIIO::Filesystem::IOMemReader memory(bytes.data(), bytes.size());
    auto in = OIIO::ImageInput::open(path.string(), nullptr, &memory);
    if (!in) throw InputError(path.string(), "cannot read image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const std::string problem = image_size_problem(spec.width, spec.height, spec.nchannels);
    if (!problem.empty()) throw InputError(path.string(), problem);
    return read_opened(*in, path, nullptr);
}

namespace {

void write_with_oiio(const std::filesystem::path& tmp, const OIIO::ImageSpec& spec,
                     OIIO::TypeDesc in_type, const void* pixels,
                     const std::filesystem::path& final_path) {
    auto out = OIIO::ImageOutput::create(tmp.string());
    if (!out)
        throw Error(fmt::format("{}: cannot create image writer: {}", final_path.string(),
                                OIIO::geterror()));
    if (!out->open(tmp.string(), spec))
        throw FileError(final_path.string(), "cannot open for writing: " + out->geterror(),
                        FileProblem::Unusable);
    if (!out->write_image(in_type, pixels))
        throw FileError(final_path.string(), "cannot write pixels: " + out->geterror(),
                        FileProblem::Failed);
    if (!out->close())
        throw FileError(final_path.string(), "cannot finish writing: " + out->geterror(),
                        FileProblem::Failed);
}

}  // namespace

void write_image(const std::filesystem::path& path, const Image& image,
                 const ImageAttributes& attributes, const ImageWriteOptions& options) {
    if (image.empty()) throw Error(path.string() + ": refusing to write an empty image");
    OIIO::ImageSpec spec(
        image.width(), image.height(), image.channels(),
        options.format == PixelFormat::Half ? OIIO::TypeDesc::HALF : OIIO::TypeDesc::FLOAT);
    if (image.channels() == 1) spec.channelnames = {"Y"};
    if (!options.compression.empty()) spec.attribute("compression", options.compression);
    for (const auto& attribute : attributes) {
        // (a named reference, not a structured binding: clang 14 cannot capture one)
        const std::string& name = attribute.first;
        std::visit(
            [&](const auto& v) {
                using T = std::decay_t<decltype(v)>;
                if constexpr (std::is_same_v<T, int>)
                    spec.attribute(name, v);
                else if constexpr (std::is_same_v<T, double>)
                    spec.attribute(name, float(v));
                else
                    spec.attribute(name, v);
            },
            attribute.second);
    }
    AtomicFile file(path);
    write_with_oiio(file.temp_path(), spec, OIIO::TypeDesc::FLOAT, image.data(), path);
    file.commit();
}

void write_png8(const std::filesystem::path& path, int width, int height, int channels,
                const std::vector<uint8_t>& pixels) {
    if (pixels.size() != size_t(width) * size_t(height) * size_t(channels))
        throw Error(path.string() + ": pixel buffer does not match the image size");
    OIIO::ImageSpec spec(width, height, channels, OIIO::TypeDesc::UINT8);
    AtomicFile file(path);
    write_with_oiio(file.temp_path(), spec, OIIO::TypeDesc::UINT8, pixels.data(), path);
    file.commit();
}

void write_preview_png(const std::filesystem::path& path, const Image& image, float exposure) {
    int out_c = image.channels() >= 3 ? 3 : 1;
    write_png8(path, image.width(), image.height(), out_c, to_srgb8(image, exposure));
}

}  // namespace btf
