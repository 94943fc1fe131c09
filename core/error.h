// The error types every btfkit layer throws: a one-line message that says where
// (a file, a line, a field or a value) and whether it was the user's input; file errors
// also say whether the file was missing (the Python module raises OSError for them).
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

/// What is wrong with a file or folder: it does not exist, it exists but cannot be opened,
/// read or written (permissions, a folder where a file was expected), or an operation on it
/// failed midway (a full disk, a failed rename or flush).
enum class FileProblem { Missing, Unusable, Failed };

/// A file or folder that cannot be used: `where` names it. Missing and unusable files are
/// bad input (exit 2); a failure midway is a runtime error (exit 1).
class FileError : public Error {
  public:
    FileError(const std::string& where, const std::string& what, FileProblem problem)
        : Error(where + ": " + what,
                problem == FileProblem::Failed ? ErrorKind::Runtime : ErrorKind::Input),
          problem_(problem) {}
    FileProblem problem() const { return problem_; }

  private:
    FileProblem problem_;
};

}  // namespace btf
