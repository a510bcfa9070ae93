#pragma once
// The one exception type of subslam. I/O and configuration problems throw it; expected outcomes
// (a lost frame, a rejected loop) are status values instead.

#include <cstddef>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>

namespace subslam {

enum class ErrorKind {
  io,                // a file could not be opened, read or written
  parse,             // a text file is malformed (the message names file and line)
  corrupt_data,      // a binary file fails its checksum, is truncated or is inconsistent
  version_mismatch,  // a file of another format version or another vocabulary
  invalid_argument,  // a value handed to the library is out of its domain (NaN, negative, ...)
  invalid_state,     // a call that the object's current state does not allow
  numeric,           // a numerical failure: not positive definite, diverged, non-finite result
  unsupported,       // a feature or format variant that subslam does not handle
};

constexpr std::string_view to_string(ErrorKind kind) noexcept {
  switch (kind) {
    case ErrorKind::io: return "io";
    case ErrorKind::parse: return "parse";
    case ErrorKind::corrupt_data: return "corrupt_data";
    case ErrorKind::version_mismatch: return "version_mismatch";
    case ErrorKind::invalid_argument: return "invalid_argument";
    case ErrorKind::invalid_state: return "invalid_state";
    case ErrorKind::numeric: return "numeric";
    case ErrorKind::unsupported: return "unsupported";
  }
  return "unknown";
}

/// Error with a kind and, where a file is involved, the file and line it concerns.
/// `what()` reads "file:line: message" (or "file: message", or just "message").
class Error : public std::runtime_error {
 public:
  Error(ErrorKind kind, const std::string& message)
      : std::runtime_error(message), kind_(kind), message_(message) {}

  Error(ErrorKind kind, std::string file, std::size_t line, const std::string& message)
      : std::runtime_error(compose(file, line, message)),
        kind_(kind),
        file_(std::move(file)),
        line_(line),
        message_(message) {}

  Error(ErrorKind kind, std::string file, const std::string& message)
      : Error(kind, std::move(file), 0, message) {}

  ErrorKind kind() const noexcept { return kind_; }
  /// The file the error concerns; empty when none.
  const std::string& file() const noexcept { return file_; }
  /// 1-based line within `file()`; 0 when not applicable.
  std::size_t line() const noexcept { return line_; }
  /// The message without the file/line prefix.
  const std::string& message() const noexcept { return message_; }

 private:
  static std::string compose(const std::string& file, std::size_t line,
                             const std::string& message) {
    if (file.empty()) return message;
    // Appends one piece at a time: `"literal" + std::string` trips GCC 12's -Wrestrict.
    std::string out;
    out.reserve(file.size() + message.size() + 24);
    out.append(file);
    if (line > 0) out.append(1, ':').append(std::to_string(line));
    out.append(": ").append(message);
    return out;
  }

  ErrorKind kind_;
  std::string file_;
  std::size_t line_ = 0;
  std::string message_;
};

}  // namespace subslam
