// SimulatedCamera: the simulator's renderer (simulator/renderer.h) as a Camera. It renders
// the directions the rig actually reached, with the sample's seed derived from the dataset's
// seed and the pair's index, so every order, thread count and resumption gives the same image.
#pragma once

#include <memory>
#include <string>

#include "acquisition/camera.h"
#include "simulator/renderer.h"

namespace btf {

class SimulatedCamera : public Camera {
  public:
    /// Builds the surface from its spec and the Embree scene once. Throws InputError for a
    /// bad spec or options.
    SimulatedCamera(const std::string& surface_spec, const RenderOptions& options);
    /// "simulated: <canonical surface spec> size=256 spp=4 shadows=on".
    std::string description() const override;
    Image capture(const CaptureRequest& request) override;
    bool concurrent() const override { return true; }

    int width() const { return renderer_->image_width(); }
    int height() const { return renderer_->image_height(); }

  private:
    std::unique_ptr<Renderer> renderer_;
};

}  // namespace btf
