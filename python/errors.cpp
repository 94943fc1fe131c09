#include "python/errors.h"

#include <pybind11/pybind11.h>

#include <exception>

#include "core/cancel.h"
#include "core/error.h"

namespace btf::python {

void register_error_translator() {
    pybind11::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const FileError& e) {
            PyErr_SetString(
                e.problem() == FileProblem::Missing ? PyExc_FileNotFoundError : PyExc_OSError,
                e.what());
        } catch (const Cancelled& e) {
            PyErr_SetString(PyExc_KeyboardInterrupt, e.what());
        } catch (const Error& e) {
            PyErr_SetString(e.kind() == ErrorKind::Input ? PyExc_ValueError : PyExc_RuntimeError,
                            e.what());
        }
    });
}

}  // namespace btf::python
