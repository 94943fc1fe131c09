// The error type every btfkit layer throws: a one-line message that says where
// (a file, a line, a field or a value) and whether it was the user's input.
#pragma once

#include <stdexcept>
#include <string>

namespace btf {

/// What went wrong, for the exit status: bad input (files, options, values) exits 2,
/// everything else (hardware, I/O, internal) exits 1.
enum class ErrorKind { Input, Runtime };

/// An error with a complete, one-line, human-readable message.
class Error : public std::runtime_error {
  public:
    explicit Error(const std::string& message, ErrorKind kind = ErrorKind::Runtime)
        : std::runtime_error(message), kind_(kind) {}
    ErrorKind kind() const { return kind_; }
    int exit_code() const { return kind_ == ErrorKind::Input ? 2 : 1; }

  private:
    ErrorKind kind_;
};

/// Bad user input: `where` is a file (optionally with :line) or an option name.
class InputError : public Error {
  public:
    InputError(const std::string& where, const std::string& what)
        : Error(where.empty() ? what : where + ": " + what, ErrorKind::Input) {}
};

}  // namespace btf
