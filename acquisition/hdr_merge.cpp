#include "acquisition/hdr_merge.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace btf {

double clipped_fraction(const Image& frame, double clip_level) {
    if (frame.empty()) return 0;
    size_t n = 0;
    for (float v : frame.values()) n += v >= clip_level;
    return double(n) / double(frame.size());
}

HdrResult merge_exposures(const std::vector<ExposureFrame>& series, const HdrMergeOptions& o) {
    if (series.empty()) throw InputError("exposures", "an HDR merge needs at least one frame");
    const Image& first = series.front().frame;
    for (const ExposureFrame& f : series) {
        if (!(f.exposure > 0) || !std::isfinite(f.exposure))
            throw InputError("exposures", fmt::format("{} is not a positive exposure", f.exposure));
        if (f.frame.width() != first.width() || f.frame.height() != first.height() ||
            f.frame.channels() != first.channels() || f.dark.size() != f.frame.size())
            throw InputError("exposures", "frames and dark frames of a series differ in size");
    }
    // Shortest first, so the fallback for pixels clipped everywhere is the least clipped.
    std::vector<size_t> order(series.size());
    for (size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(),
              [&](size_t a, size_t b) { return series[a].exposure < series[b].exposure; });
    HdrResult out;
    out.radiance = Image(first.width(), first.height(), first.channels());
    const int channels = first.channels();
    if (o.response && o.response->size() != 256)
        throw InputError("camera response", "needs 256 entries");
    auto lin = [&](float stored, size_t i) {
        return o.response ? double(linearise(*o.response, stored, int(i % size_t(channels))))
                          : double(stored);
    };
    size_t clipped = 0, dark = 0;
    for (size_t i = 0; i < first.size(); ++i) {
        double signal = 0, time = 0;
        bool any_unclipped = false;
        for (size_t k : order) {
            const ExposureFrame& f = series[k];
            double raw = f.frame.data()[i];
            if (raw >= o.clip_level) continue;
            any_unclipped = true;
            double s = lin(float(raw), i) - lin(f.dark.data()[i], i);
            if (s < o.noise_floor) continue;
            signal += s;
            time += f.exposure;
        }
        float v;
        if (time > 0) {
            v = float(signal / time);
        } else if (!any_unclipped) {
            const ExposureFrame& f = series[order.front()];
            v = float((lin(f.frame.data()[i], i) - lin(f.dark.data()[i], i)) / f.exposure);
            ++clipped;
        } else {
            // Under the floor everywhere: the longest unclipped exposure's estimate.
            v = 0;
            for (auto it = order.rbegin(); it != order.rend(); ++it) {
                const ExposureFrame& f = series[*it];
                if (f.frame.data()[i] >= o.clip_level) continue;
                v = float((lin(f.frame.data()[i], i) - lin(f.dark.data()[i], i)) / f.exposure);
                break;
            }
            ++dark;
        }
        out.radiance.data()[i] = v;
    }
    out.clipped_fraction = double(clipped) / double(first.size());
    out.dark_fraction = double(dark) / double(first.size());
    return out;
}

std::vector<double> bracket_exposures(const std::function<double(double)>& clipped_at,
                                      const BracketOptions& o) {
    std::vector<double> taken;
    double t = o.start_exposure;
    while (int(taken.size()) < o.max_frames - 1) {
        taken.push_back(t);
        if (clipped_at(t) <= o.max_clipped || t / o.step < o.min_exposure) break;
        t /= o.step;
    }
    taken.push_back(o.start_exposure * o.step);
    return taken;
}

}  // namespace btf
