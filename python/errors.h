// How btfkit's C++ errors reach Python: one translator maps each library error to the
// Python exception a numpy user expects, with the library's one-line message unchanged.
//   btf::FileError  -> FileNotFoundError (a missing file or folder), else OSError
//   btf::Cancelled  -> KeyboardInterrupt (a call stopped by Ctrl-C; see interrupt.h)
//   btf::Error      -> ValueError for bad input (ErrorKind::Input), else RuntimeError
// The bindings check their own arguments by throwing btf::InputError, so that every
// message has the library's form "<where>: <what>".
#pragma once

namespace btf::python {

/// Installs the translator (once, when the module is imported).
void register_error_translator();

}  // namespace btf::python
