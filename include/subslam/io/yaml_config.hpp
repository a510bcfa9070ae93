#pragma once
// A YAML (or XML/JSON) parameter file read through OpenCV's FileStorage, with typed getters
// whose errors name the file and the key: a missing required key, a value of the wrong type, a
// NaN or a fractional integer is an Error(parse), never a silent zero. Keys are top-level names
// as ORB-SLAM writes them ("Camera.fx" is one key, the dot is part of the name).

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <opencv2/core.hpp>

#include "subslam/core/error.hpp"

namespace subslam {

class YamlConfig {
 public:
  /// Opens `file`; Error(io) when it does not exist, Error(parse) when OpenCV cannot parse it.
  explicit YamlConfig(const std::filesystem::path& file) : file_(file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw Error(ErrorKind::io, file.string(), "configuration file not found");
    std::ifstream in(file, std::ios::binary);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw Error(ErrorKind::io, file.string(), "cannot read");
    // FileStorage insists on a "%YAML" directive; plain YAML files written by hand often lack
    // it. Prepending one keeps OpenCV's line numbers off by one, which is a fair price.
    refuse_indented_top_level(text, file);
    const auto first = text.find_first_not_of(" \t\r\n");
    if (first == std::string::npos || (text[first] != '%' && text[first] != '<' && text[first] != '{'))
      text.insert(0, "%YAML:1.0\n");
    try {
      storage_ = std::make_shared<cv::FileStorage>(text, cv::FileStorage::READ | cv::FileStorage::MEMORY);
    } catch (const cv::Exception& e) {
      throw Error(ErrorKind::parse, file.string(), "cannot parse: " + e.msg);
    } catch (const std::exception& e) {
      // OpenCV's parser lets some malformed inputs escape as std::length_error and the like.
      throw Error(ErrorKind::parse, file.string(), std::string("cannot parse: ") + e.what());
    }
    if (!storage_->isOpened()) throw Error(ErrorKind::parse, file.string(), "cannot parse");
    // Keys are looked up in the first document only, which must be a map: FileNode lookups
    // assert (cv::Exception) on anything else, and FileStorage::operator[] would also search
    // later documents ("---"), whatever their kind.
    root_ = storage_->root();
    if (!root_.isMap())
      throw Error(ErrorKind::parse, file.string(), "the top level is not a map of 'key: value' lines");
  }

  const std::filesystem::path& file() const { return file_; }

  /// The first document's top-level map.
  const cv::FileNode& root() const { return root_; }

  bool has(std::string_view key) const { return !node(key).empty(); }

  /// The raw node (empty when absent), for nested structures.
  cv::FileNode node(std::string_view key) const { return root_[std::string(key)]; }

  /// The child `key` of a map node `parent` (named `parent_key` in messages); empty when
  /// absent, an Error when `parent` is not a map.
  cv::FileNode child(const cv::FileNode& parent, std::string_view parent_key,
                     std::string_view key) const {
    if (!parent.isMap()) fail(parent_key, "expected a map holding '" + std::string(key) + "'");
    return parent[std::string(key)];
  }

  double get_double(std::string_view key) const { return to_double(required(key), key); }
  double get_double(std::string_view key, double fallback) const {
    return has(key) ? get_double(key) : fallback;
  }
  std::optional<double> find_double(std::string_view key) const {
    if (!has(key)) return std::nullopt;
    return get_double(key);
  }

  int get_int(std::string_view key) const { return to_int(required(key), key); }
  int get_int(std::string_view key, int fallback) const {
    return has(key) ? get_int(key) : fallback;
  }

  /// true/false, or 0/1 as ORB-SLAM writes flags.
  bool get_bool(std::string_view key) const {
    const cv::FileNode n = required(key);
    if (n.isString()) {
      const std::string s = n.string();
      if (s == "true" || s == "True" || s == "TRUE") return true;
      if (s == "false" || s == "False" || s == "FALSE") return false;
    } else if (n.isInt() || n.isReal()) {
      const int v = to_int(n, key);
      if (v == 0 || v == 1) return v == 1;
    }
    fail(key, "expected true/false or 0/1");
  }
  bool get_bool(std::string_view key, bool fallback) const {
    return has(key) ? get_bool(key) : fallback;
  }

  std::string get_string(std::string_view key) const {
    const cv::FileNode n = required(key);
    if (!n.isString()) fail(key, "expected a string");
    return n.string();
  }
  std::string get_string(std::string_view key, const std::string& fallback) const {
    return has(key) ? get_string(key) : fallback;
  }

  /// A sequence of numbers (`key: [1, 2, 3]`), optionally of a required length.
  std::vector<double> get_doubles(std::string_view key, std::optional<std::size_t> size = {}) const {
    return to_doubles(required(key), key, size);
  }

  /// The numbers of a sequence node (for nested nodes such as EuRoC's `T_BS: {data: [...]}`).
  std::vector<double> to_doubles(const cv::FileNode& n, std::string_view key,
                                 std::optional<std::size_t> size = {}) const {
    if (!n.isSeq()) fail(key, "expected a sequence of numbers");
    std::vector<double> values;
    values.reserve(n.size());
    for (const cv::FileNode& item : n) values.push_back(to_double(item, key));
    if (size && values.size() != *size)
      fail(key, "expected " + std::to_string(*size) + " numbers, found " +
                    std::to_string(values.size()));
    return values;
  }

  [[noreturn]] void fail(std::string_view key, const std::string& message) const {
    throw Error(ErrorKind::parse, file_.string(), "key '" + std::string(key) + "': " + message);
  }

 private:
  // OpenCV 4.6's YAML parser loops forever on some inputs whose top-level map is indented (a
  // dedented line with "---" after it; found by tests/fuzz). Parameter files put their keys in
  // column 0, so an indented first key is refused before the parser sees it.
  static void refuse_indented_top_level(const std::string& text, const std::filesystem::path& file) {
    std::size_t at = 0, line = 0;
    while (at < text.size()) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      ++line;
      const std::string_view content = std::string_view(text).substr(at, end - at);
      const auto first = content.find_first_not_of(" \t\r");
      if (first != std::string_view::npos && content[first] != '#' && content[first] != '%' &&
          content.substr(first, 3) != "---") {
        if (first != 0)
          throw Error(ErrorKind::parse, file.string(), line,
                      "the first key is indented; top-level keys start in column 0");
        return;
      }
      at = end + 1;
    }
  }

  cv::FileNode required(std::string_view key) const {
    cv::FileNode n = node(key);
    if (n.empty()) fail(key, "missing");
    return n;
  }

  double to_double(const cv::FileNode& n, std::string_view key) const {
    if (!n.isInt() && !n.isReal()) fail(key, "expected a number");
    const double v = n.isInt() ? static_cast<double>(static_cast<int>(n)) : static_cast<double>(n);
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  }

  int to_int(const cv::FileNode& n, std::string_view key) const {
    if (n.isInt()) return static_cast<int>(n);
    const double v = to_double(n, key);
    if (v != std::floor(v) || std::abs(v) > 2e9) fail(key, "expected an integer");
    return static_cast<int>(v);
  }

  std::filesystem::path file_;
  std::shared_ptr<cv::FileStorage> storage_;
  cv::FileNode root_;  // refers into *storage_
};

}  // namespace subslam
