#include "acquisition/mpi_render.h"

#include <fmt/format.h>
#include <mpi.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <type_traits>

#include "acquisition/capture_session.h"
#include "acquisition/ordered_pipeline.h"
#include "acquisition/sample_writer.h"
#include "core/error.h"

namespace btf {

namespace {

constexpr int kHeaderTag = 1, kPayloadTag = 2;

/// A request as it travels: the same bytes on every rank (Direction is three doubles).
struct RequestMessage {
    int32_t step, view, light;
    uint64_t seed, sample_index;
    Direction view_dir, light_dir;
};
static_assert(std::is_trivially_copyable_v<RequestMessage>);

/// What precedes a picture: its index, size, and the length of the failure text (0: a
/// picture follows; otherwise the text follows and there is no picture).
struct SampleHeader {
    uint64_t index;
    int32_t width, height, channels;
    uint64_t failure_bytes;
    int32_t measured;  ///< 1: the camera measured the directions below
    Direction view, light;
};
static_assert(std::is_trivially_copyable_v<SampleHeader>);

int mpi_count(size_t n, const char* what) {
    if (n > size_t(std::numeric_limits<int>::max()))
        throw Error(fmt::format("mpi render: {} of {} exceeds MPI's int count", what, n));
    return int(n);
}

void broadcast_requests(std::vector<RequestMessage>& messages, uint64_t count) {
    MPI_Bcast(&count, 1, MPI_UINT64_T, 0, MPI_COMM_WORLD);
    messages.resize(count);
    if (count > 0)
        MPI_Bcast(messages.data(), mpi_count(count * sizeof(RequestMessage), "the requests"),
                  MPI_BYTE, 0, MPI_COMM_WORLD);
}

}  // namespace

MpiRenderShare::MpiRenderShare(const MpiSession& session) : session_(session) {}

void MpiRenderShare::begin(const std::vector<CaptureRequest>& pending) {
    std::vector<RequestMessage> messages;
    for (const CaptureRequest& r : pending)
        messages.push_back(
            {r.step, r.view, r.light, r.seed, r.sample_index, r.view_dir, r.light_dir});
    begun_ = true;
    pending_ = pending.size();
    for (size_t i = 0; i < pending_; ++i) expected_ += renders_here(i) ? 0 : 1;
    broadcast_requests(messages, messages.size());
}

bool MpiRenderShare::renders_here(size_t index) const {
    return index % size_t(session_.size()) == size_t(session_.rank());
}

RenderedSample MpiRenderShare::receive(size_t index) {
    const int source = int(index % size_t(session_.size()));
    SampleHeader h{};
    MPI_Recv(&h, int(sizeof h), MPI_BYTE, source, kHeaderTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (h.index != index)
        throw Error(fmt::format("mpi render: rank {} sent sample {} where {} was due", source,
                                h.index, index));
    RenderedSample s;
    if (h.measured) s.measured = MeasuredDirections{h.view, h.light};
    if (h.failure_bytes > 0) {
        s.failure.resize(h.failure_bytes);
        MPI_Recv(s.failure.data(), mpi_count(h.failure_bytes, "a failure text"), MPI_CHAR, source,
                 kPayloadTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    } else {
        s.image = Image(h.width, h.height, h.channels);
        MPI_Recv(s.image.data(), mpi_count(s.image.size(), "a picture"), MPI_FLOAT, source,
                 kPayloadTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    }
    ++received_;
    return s;
}

bool MpiRenderShare::finish() {
    if (!begun_) {
        std::vector<RequestMessage> none;
        broadcast_requests(none, 0);
        begun_ = true;
        return true;
    }
    return received_ == expected_;
}

MpiRenderReport render_share_of_rank(const MpiSession& session, const std::filesystem::path& dir,
                                     const CaptureOptions& options) {
    std::vector<RequestMessage> messages;
    broadcast_requests(messages, 0);  // the count comes from rank 0
    MpiRenderReport report;
    if (messages.empty()) return report;
    const auto t0 = std::chrono::steady_clock::now();
    CaptureCamera job = camera_of_capture(dir);
    const std::unique_ptr<Camera>& camera = job.camera;
    CaptureOptions o = options;
    o.camera_attempts = job.attempts;  // as rank 0 retries its own
    const size_t n = size_t(session.size()), me = size_t(session.rank());
    const CaptureLog log = capture_log_or_stderr(options.log);

    struct Sample {
        size_t index = 0;
        RenderedSample result;
    };
    size_t next = me;
    auto shoot = [&](Sample s) {
        const RequestMessage& m = messages[s.index];
        CaptureRequest r;
        r.step = m.step;
        r.view = m.view;
        r.light = m.light;
        r.seed = m.seed;
        r.sample_index = m.sample_index;
        r.view_dir = m.view_dir;
        r.light_dir = m.light_dir;
        capture_with_retries(*camera, r, o, log, s.result);
        return s;
    };
    auto send = [&](Sample s) {  // in order, one at a time
        const Image& img = s.result.image;
        const std::string& failure = s.result.failure;
        const std::optional<MeasuredDirections>& measured = s.result.measured;
        SampleHeader h{s.index,
                       img.width(),
                       img.height(),
                       img.channels(),
                       img.empty() ? std::max<uint64_t>(failure.size(), 1) : 0,
                       measured ? 1 : 0,
                       measured ? measured->view : Direction(),
                       measured ? measured->light : Direction()};
        MPI_Send(&h, int(sizeof h), MPI_BYTE, 0, kHeaderTag, MPI_COMM_WORLD);
        if (h.failure_bytes > 0) {
            std::string text = failure.empty() ? std::string("?") : failure;
            MPI_Send(text.data(), mpi_count(text.size(), "a failure text"), MPI_CHAR, 0,
                     kPayloadTag, MPI_COMM_WORLD);
            ++report.failed;
        } else {
            MPI_Send(img.data(), mpi_count(img.size(), "a picture"), MPI_FLOAT, 0, kPayloadTag,
                     MPI_COMM_WORLD);
            ++report.rendered;
        }
    };
    const auto take = [&]() -> std::optional<Sample> {
        if (next >= messages.size()) return std::nullopt;
        Sample s{next, {}};
        next += n;
        return s;
    };
    run_in_order<Sample>(camera->concurrent(), take, shoot, send);
    report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return report;
}

}  // namespace btf
