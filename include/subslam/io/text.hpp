#pragma once
// Shared plumbing of the text readers and writers: line iteration that skips comments, number
// parsing that names the file and line of a bad value, shortest round-trip number formatting
// and atomic file replacement. Internals (subslam::detail); the public readers build on them.

#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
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

/// Writes through `write` into a temporary file next to `path`, then renames it over `path`, so
/// a reader never sees half a file and a failed write leaves the old file in place.
inline void write_file_atomically(const std::filesystem::path& path,
                                  const std::function<void(std::ostream&)>& write) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (path.has_parent_path() && !fs::exists(path.parent_path(), ec))
    throw Error(ErrorKind::io, path.string(), "the folder does not exist");
  fs::path temporary = path;
  temporary += ".tmp~";
  {
    std::ofstream out(temporary, std::ios::binary | std::ios::trunc);
    if (!out) throw Error(ErrorKind::io, path.string(), "cannot open for writing");
    write(out);
    out.flush();
    if (!out) {
      out.close();
      fs::remove(temporary, ec);
      throw Error(ErrorKind::io, path.string(), "write failed");
    }
  }
  fs::rename(temporary, path, ec);
  if (ec) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw Error(ErrorKind::io, path.string(), "cannot replace the file: " + ec.message());
  }
}

}  // namespace subslam::detail
