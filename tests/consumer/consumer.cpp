// A downstream program: plans the default capture on the default rig and synthesizes an image
// from a TensorTexture file, through an installed btfkit's public headers.
#include <btfkit/core/sampling.h>
#include <btfkit/fitting/synthesis.h>
#include <btfkit/fitting/ttex.h>
#include <btfkit/rig/rig_model.h>
#include <btfkit/rig/schedule.h>

#include <cmath>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: consumer MODEL.ttex\n");
        return 2;
    }
    try {
        const btf::RigModel rig = btf::load_rig("arm4");
        const btf::Schedule schedule =
            btf::plan_schedule(rig, btf::load_sampling("tensortextures-777"));
        std::printf("planned %zu steps, %.0f s\n", schedule.steps.size(), schedule.total_s);

        const btf::TensorTexture model = btf::read_ttex(argv[1]);
        const btf::Synthesizer synth(model);
        const btf::Image image =
            synth.render(btf::Direction::from_spherical(btf::Degrees{30}, btf::Degrees{0}),
                         btf::Direction::from_spherical(btf::Degrees{45}, btf::Degrees{90}));
        double sum = 0;
        for (size_t i = 0; i < image.size(); ++i) sum += image.data()[i];
        const double mean = sum / double(image.size());
        std::printf("synthesized %dx%d, mean %.4f\n", image.width(), image.height(), mean);
        return schedule.steps.empty() || !std::isfinite(mean) || mean <= 0 ? 1 : 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "consumer: %s\n", e.what());
        return 1;
    }
}
