#include "acquisition/camera_response.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/photo.hpp>

#include "core/error.h"
#include "core/srgb.h"

namespace btf {

CameraResponse recover_camera_response(const std::vector<Image>& frames,
                                       const std::vector<double>& exposures) {
    if (frames.size() < 3 || frames.size() != exposures.size())
        throw InputError("response calibration",
                         fmt::format("needs at least 3 frames with their exposures ({} frames, {} "
                                     "exposures)",
                                     frames.size(), exposures.size()));
    std::vector<cv::Mat> images;
    std::vector<float> times;
    for (size_t i = 0; i < frames.size(); ++i) {
        const Image& f = frames[i];
        if (f.channels() != 3 || f.width() != frames[0].width() || f.height() != frames[0].height())
            throw InputError(
                "response calibration",
                fmt::format("frame {} is {} x {} x {}, the first {} x {} x 3", i, f.width(),
                            f.height(), f.channels(), frames[0].width(), frames[0].height()));
        if (!(exposures[i] > 0) || !std::isfinite(exposures[i]))
            throw InputError("response calibration",
                             fmt::format("exposure {} is not positive", exposures[i]));
        cv::Mat m(f.height(), f.width(), CV_8UC3);
        for (int y = 0; y < f.height(); ++y)
            for (int x = 0; x < f.width(); ++x)
                for (int c = 0; c < 3; ++c)
                    m.at<cv::Vec3b>(y, x)[c] =
                        uint8_t(std::lround(std::clamp(f.at(x, y, c), 0.0f, 1.0f) * 255.0f));
        images.push_back(m);
        times.push_back(float(exposures[i]));
    }
    // Samples on a regular grid (random = false) keep the result deterministic.
    cv::Ptr<cv::CalibrateDebevec> debevec = cv::createCalibrateDebevec(200, 10.0f, false);
    cv::Mat response;
    debevec->process(images, response, times);
    // The response is known up to a scale per channel; code 128 gets its nominal sRGB value
    // (the scale cancels in the white-reference normalisation anyway).
    const float mid = srgb_to_linear(128.0f / 255.0f);
    CameraResponse out(256);
    for (int z = 0; z < 256; ++z)
        for (int c = 0; c < 3; ++c)
            out[size_t(z)][size_t(c)] =
                mid * response.at<cv::Vec3f>(z, 0)[c] / response.at<cv::Vec3f>(128, 0)[c];
    return out;
}

CameraResponse srgb_response() {
    CameraResponse out(256);
    for (int z = 0; z < 256; ++z) {
        float v = srgb_to_linear(float(z) / 255.0f);
        out[size_t(z)] = {v, v, v};
    }
    return out;
}

}  // namespace btf
