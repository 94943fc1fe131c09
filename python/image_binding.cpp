// btfkit.read_image and btfkit.write_image: linear float images in and out of files
// (OpenImageIO), so that a notebook can save what it synthesizes without other packages.
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <cctype>

#include "core/error.h"
#include "python/arrays.h"
#include "python/bindings.h"
#include "python/interrupt.h"

namespace btf::python {

namespace {

std::string lower_extension(const std::filesystem::path& path) {
    std::string e = path.extension().string();
    std::transform(e.begin(), e.end(), e.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return e;
}

void write(const std::filesystem::path& path, py::handle array, double exposure,
           const std::string& pixel_format) {
    PixelFormat format = PixelFormat::Half;
    if (pixel_format == "float")
        format = PixelFormat::Float;
    else if (pixel_format != "half")
        throw InputError("pixel_format", "'" + pixel_format + "' is not half or float");
    if (!(exposure > 0)) throw InputError("exposure", "must be > 0");
    const Image image = image_from(array, "image");
    const bool preview = lower_extension(path) == ".png";
    run_interruptible([&](const CancelCheck&) {
        if (preview)
            write_preview_png(path, image, float(exposure));
        else
            write_image(path, image, {}, {format, "zip"});
    });
}

}  // namespace

void bind_images(py::module_& m) {
    m.def(
        "read_image",
        [](const std::filesystem::path& path) {
            return image_array(
                run_interruptible([&](const CancelCheck&) { return read_image(path); }));
        },
        py::arg("path"),
        R"(Reads an image (OpenEXR, PNG, TIFF, ...: anything OpenImageIO reads) as stored.

Returns an (H, W, C) float32 array (no colour conversion). FileNotFoundError if the
file is missing, ValueError if it cannot be decoded.)");
    m.def("write_image", &write, py::arg("path"), py::arg("image"), py::kw_only(),
          py::arg("exposure") = 1.0, py::arg("pixel_format") = "half",
          R"(Writes a linear image atomically.

Parameters
----------
path : str or os.PathLike
    ``.png``: an 8-bit sRGB preview (linear values times ``exposure``, clipped); any other
    extension (``.exr``, ``.tif``): the linear values, as OpenImageIO writes that format.
image : array_like, (H, W, C) or (H, W)
    Linear values (converted to float32).
exposure : float
    Scale applied before the sRGB encoding of a PNG (pi shows a white plane lit head-on
    as white).
pixel_format : str
    "half" or "float" for EXR files.)");
}

}  // namespace btf::python
