// TensorSource: where the fit's passes read the data tensor. Each pass visits the tensor as
// slabs — DataTensors of consecutive pixel blocks, in pixel order — so one whole tensor in
// memory is one slab, and a packed store larger than memory streams as many (see
// fitting/packed_source.h). Processes that share a tensor (MPI ranks, each with its own
// range of blocks) sum their Grams and gather the basis through the two hooks.
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <functional>

#include "fitting/data_tensor.h"

namespace btf {

class TensorSource {
  public:
    virtual ~TensorSource() = default;
    virtual int views() const = 0;
    virtual int lights() const = 0;
    /// Values per image of the whole tensor (all processes' blocks).
    virtual size_t pixels() const = 0;
    /// Calls visit(slab, first) for this process's slabs in pixel order; `first` is the
    /// slab's first pixel in the whole image. `pass` names the pass (for progress).
    virtual void for_each_slab(const char* pass,
                               const std::function<void(const DataTensor&, size_t)>& visit) = 0;
    /// Sums a Gram matrix over the processes sharing the tensor (nothing alone).
    virtual void sum(Eigen::MatrixXd& gram) { (void)gram; }
    /// Completes `images` consecutive images of pixels() values each, of which this process
    /// wrote the pixel ranges of its own slabs (nothing alone).
    virtual void gather(float* images, size_t count) {
        (void)images;
        (void)count;
    }
    /// The largest of `value` over the processes (itself alone).
    virtual double max(double value) { return value; }
};

/// A tensor in memory: one slab.
class MemorySource final : public TensorSource {
  public:
    explicit MemorySource(const DataTensor& D) : D_(D) {}
    int views() const override { return D_.views(); }
    int lights() const override { return D_.lights(); }
    size_t pixels() const override { return D_.pixels(); }
    void for_each_slab(const char*,
                       const std::function<void(const DataTensor&, size_t)>& visit) override {
        visit(D_, 0);
    }

  private:
    const DataTensor& D_;
};

}  // namespace btf
