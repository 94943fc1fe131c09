// Animated GIFs through OpenImageIO (its GIF writer takes the frame rate from the
// "FramesPerSecond" rational attribute and appends frames as subimages), written atomically.
#include "core/gif.h"

#include <fmt/format.h>

#include <OpenImageIO/imageio.h>

#include "core/atomic_file.h"
#include "core/error.h"

namespace btf {

void write_animated_gif(const std::filesystem::path& path, int width, int height,
                        const std::vector<std::vector<uint8_t>>& frames, int fps) {
    if (frames.empty()) throw Error(fmt::format("{}: no frames to write", path.string()));
    AtomicFile file(path);
    const std::string temp = file.temp_path().string();
    auto out = OIIO::ImageOutput::create(temp);
    if (!out || !out->supports("multiimage"))
        throw Error(fmt::format("{}: OpenImageIO cannot write animated GIF", path.string()));
    OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
    const int rate[2] = {fps, 1};
    spec.attribute("FramesPerSecond", OIIO::TypeRational, rate);
    spec.attribute("oiio:Movie", 1);
    std::vector<OIIO::ImageSpec> specs(frames.size(), spec);
    auto fail = [&](const std::string& what) {
        return Error(fmt::format("{}: {}: {}", path.string(), what, out->geterror()));
    };
    if (!out->open(temp, int(specs.size()), specs.data())) throw fail("cannot open");
    for (size_t i = 0; i < frames.size(); ++i) {
        if (frames[i].size() != size_t(width) * size_t(height) * 3)
            throw Error(fmt::format("{}: frame {} has the wrong size", path.string(), i));
        if (i > 0 && !out->open(temp, spec, OIIO::ImageOutput::AppendSubimage))
            throw fail(fmt::format("cannot append frame {}", i));
        if (!out->write_image(OIIO::TypeDesc::UINT8, frames[i].data()))
            throw fail(fmt::format("cannot write frame {}", i));
    }
    if (!out->close()) throw fail("cannot finish");
    file.commit();
}

int count_frames(const std::filesystem::path& path) {
    auto in = OIIO::ImageInput::open(path.string());
    if (!in) throw InputError(path.string(), "cannot read: " + OIIO::geterror());
    int n = 0;
    while (in->seek_subimage(n, 0)) ++n;
    return n;
}

}  // namespace btf
