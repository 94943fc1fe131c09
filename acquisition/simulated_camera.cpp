#include "acquisition/simulated_camera.h"

#include <fmt/format.h>

#include "simulator/random.h"

namespace btf {

SimulatedCamera::SimulatedCamera(const std::string& surface_spec, const RenderOptions& options)
    : renderer_(std::make_unique<Renderer>(make_surface(surface_spec), options)) {}

std::string SimulatedCamera::description() const {
    const RenderOptions& o = renderer_->options();
    return fmt::format("simulated: {} size={} spp={} shadows={}", renderer_->surface().spec, o.size,
                       o.spp, o.shadows ? "on" : "off");
}

Image SimulatedCamera::capture(const CaptureRequest& r) {
    return renderer_->render(r.view_dir, r.light_dir, sample_seed(r.seed, r.sample_index));
}

}  // namespace btf
