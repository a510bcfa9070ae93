#pragma once
// Shared plumbing of the text readers and writers: line iteration that skips comments, number
// parsing that names the file and line of a bad value, shortest round-trip number formatting
// and atomic file replacement. Internals (subslam::detail); the public readers build on them.

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <thread>
#include <vector>

#include "subslam/core/error.hpp"

namespace subslam::detail {

/// Reads a text file line by line, skipping empty lines and lines whose first non-blank
/// character is '#', and keeps the 1-based number of the line last returned for messages.
class LineReader {
 public:
  explicit LineReader(const std::filesystem::path& file) : file_(file.string()), in_(file) {
    std::error_code ec;
    if (std::filesystem::is_directory(file, ec))
      throw Error(ErrorKind::io, file_, "is a directory, expected a file");
    if (!in_) throw Error(ErrorKind::io, file_, "cannot open for reading");
  }

  /// The next line with content (trailing '\r' removed); false at the end of the file.
  bool next(std::string_view& line) {
    while (std::getline(in_, buffer_)) {
      ++line_number_;
      if (!buffer_.empty() && buffer_.back() == '\r') buffer_.pop_back();
      const auto first = buffer_.find_first_not_of(" \t");
      if (first == std::string::npos || buffer_[first] == '#') continue;
      line = std::string_view(buffer_).substr(first);
      return true;
    }
    if (in_.bad()) throw Error(ErrorKind::io, file_, "read error");
    return false;
  }

  std::size_t line_number() const { return line_number_; }
  const std::string& file() const { return file_; }

  [[noreturn]] void fail(const std::string& message) const {
    throw Error(ErrorKind::parse, file_, line_number_, message);
  }

 private:
  std::string file_;
  std::ifstream in_;
  std::string buffer_;
  std::size_t line_number_ = 0;
};

/// Splits at any of `separators`, dropping empty fields (so runs of blanks count once) and
/// trimming blanks around each field (so "1, 2" splits like "1,2").
inline void split_fields(std::string_view line, std::string_view separators,
                         std::vector<std::string_view>& fields) {
  fields.clear();
  std::size_t start = 0;
  while (start <= line.size()) {
    std::size_t end = line.find_first_of(separators, start);
    if (end == std::string_view::npos) end = line.size();
    std::string_view field = line.substr(start, end - start);
    const auto first = field.find_first_not_of(" \t");
    if (first != std::string_view::npos) {
      const auto last = field.find_last_not_of(" \t");
      fields.push_back(field.substr(first, last - first + 1));
    }
    start = end + 1;
  }
}

/// A finite double, or nothing when `text` is not one number (trailing junk, NaN, inf).
inline std::optional<double> to_finite_double(std::string_view text) {
  if (!text.empty() && text.front() == '+') text.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(value))
    return std::nullopt;
  return value;
}

inline double parse_double(const LineReader& reader, std::string_view text, std::string_view what) {
  if (const auto value = to_finite_double(text)) return *value;
  reader.fail(std::string(what) + " is not a finite number: '" + std::string(text) + "'");
}

inline std::int64_t parse_int64(const LineReader& reader, std::string_view text,
                                std::string_view what) {
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size())
    reader.fail(std::string(what) + " is not an integer: '" + std::string(text) + "'");
  return value;
}

/// Shortest text that reads back to exactly `value`.
inline void append_double(std::string& out, double value) {
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  (void)ec;  // 32 characters hold any double's shortest form
  out.append(buffer, end);
}

/// A temporary name next to `path` that no other writer uses at the same time: the process id,
/// a per-process counter and the thread keep two writers (threads or processes) apart.
inline std::filesystem::path unique_temporary_path(const std::filesystem::path& path) {
  static std::atomic<unsigned long> counter{0};
  const auto thread = std::hash<std::thread::id>{}(std::this_thread::get_id()) % 100000;
  // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on "." + std::string.
  std::string name(1, '.');
  name.append(path.filename().string()).append(".tmp~").append(std::to_string(::getpid()));
  name.append(1, '.').append(std::to_string(thread)).append(1, '.');
  name.append(std::to_string(counter.fetch_add(1)));
  return path.parent_path() / name;
}

/// Replaces `path` by `bytes` so that, whatever happens (an error, a crash, SIGKILL, power loss
/// after return), `path` holds either its old content or all of `bytes`: the bytes go to a
/// unique temporary file in the same folder, are flushed and fsync'ed, the file is renamed over
/// `path` (atomic on POSIX), and the folder is fsync'ed so that the rename itself is durable.
/// A failed write removes the temporary file and leaves `path` as it was. A writer killed before
/// the rename may leave a temporary file (`.<name>.tmp~<pid>...`) behind; it is never read.
inline void write_file_atomically(const std::filesystem::path& path, std::string_view bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path() && !fs::is_directory(path.parent_path(), ec))
    throw Error(ErrorKind::io, path.string(), "the folder does not exist");
  const fs::path temporary = unique_temporary_path(path);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0)
    throw Error(ErrorKind::io, path.string(), std::string("cannot open for writing: ") + std::strerror(errno));
  const auto fail = [&](const char* what) {
    const std::string reason = std::strerror(errno);
    ::close(fd);
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw Error(ErrorKind::io, path.string(), std::string(what) + ": " + reason);
  };
  for (std::size_t done = 0; done < bytes.size();) {
    const ::ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) fail("cannot flush to disk");
  if (::close(fd) != 0) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw Error(ErrorKind::io, path.string(), "write failed on close");
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw Error(ErrorKind::io, path.string(), "cannot replace the file: " + ec.message());
  }
  // Makes the rename durable; some file systems refuse fsync on a folder, which is not an error.
  const fs::path folder = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (const int dir = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dir >= 0) {
    (void)::fsync(dir);
    ::close(dir);
  }
}

/// The same, with the content produced by `write` into a memory stream first.
inline void write_file_atomically(const std::filesystem::path& path,
                                  const std::function<void(std::ostream&)>& write) {
  std::ostringstream out(std::ios::binary);
  write(out);
  if (!out) throw Error(ErrorKind::io, path.string(), "formatting the content failed");
  write_file_atomically(path, std::string_view(out.view()));
}

}  // namespace subslam::detail
