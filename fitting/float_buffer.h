// FloatBuffer: a large float array for tensors and bases. Big buffers are 2 MiB aligned and
// advised to use transparent huge pages: on virtual machines first-touch page faults on
// 4 KiB pages can cost more than the arithmetic (measured: ~1 s per 200 MB here).
#pragma once

#include <cstddef>
#include <memory>

namespace btf {

class FloatBuffer {
public:
    FloatBuffer() = default;
    /// n floats, all zero (touched in parallel so the pages land on the threads' nodes).
    explicit FloatBuffer(size_t n);
    FloatBuffer(const FloatBuffer& other);
    FloatBuffer& operator=(const FloatBuffer& other);
    FloatBuffer(FloatBuffer&&) noexcept = default;
    FloatBuffer& operator=(FloatBuffer&&) noexcept = default;

    size_t size() const { return size_; }
    bool empty() const { return size_ == 0; }
    float* data() { return data_.get(); }
    const float* data() const { return data_.get(); }
    float& operator[](size_t i) { return data_[i]; }
    float operator[](size_t i) const { return data_[i]; }
    float* begin() { return data(); }
    float* end() { return data() + size_; }
    const float* begin() const { return data(); }
    const float* end() const { return data() + size_; }

private:
    struct Free {
        void operator()(float* p) const;
    };
    std::unique_ptr<float[], Free> data_;
    size_t size_ = 0;
};

}  // namespace btf
