// CommandCamera: a real camera driven by an external program, e.g.
//   gphoto2 --capture-image-and-download --force-overwrite --filename {path}
// The template's {path}, {view}, {light} and {step} are substituted (the path shell-quoted),
// the command runs under /bin/sh with a timeout, and the file it wrote is read back.
#pragma once

#include <filesystem>
#include <string>

#include "acquisition/camera.h"

namespace btf {

struct CommandCameraOptions {
    std::string command_template;       ///< must contain {path}
    std::filesystem::path scratch_dir;  ///< where {path} points (the dataset's images/ folder)
    std::string extension = "jpg";      ///< of the file the command writes (OpenImageIO reads it)
    double timeout_s = 30;              ///< the command is killed (with its children) after this
    bool srgb = true;                   ///< the file is sRGB-encoded (JPEG): decode to linear
};

class CommandCamera : public Camera {
  public:
    /// Throws InputError for a template without {path} or with an unknown {placeholder}.
    explicit CommandCamera(CommandCameraOptions options);
    std::string description() const override;
    Image capture(const CaptureRequest& request) override;

    /// The shell command for a request and a path (for messages and tests).
    std::string command_for(const CaptureRequest& request, const std::filesystem::path& path) const;

  private:
    CommandCameraOptions options_;
};

/// Quotes a string for /bin/sh ('...' with embedded quotes escaped).
std::string shell_quote(const std::string& s);

}  // namespace btf
