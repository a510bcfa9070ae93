#pragma once
// Parameter files in the YAML subset that ORB-SLAM and ASL (EuRoC) configuration files use,
// read by a small parser of our own, with typed getters whose errors name the file, the line
// and the key: a missing required key, a value of the wrong type, a NaN or a fractional
// integer is an Error(parse), never a silent zero. Keys are top-level names as ORB-SLAM writes
// them ("Camera.fx" is one key, the dot is part of the name).
//
// The subset, and nothing else (anything outside it is an Error(parse) naming the line):
//   %YAML:1.0                     directives before the first key (skipped)
//   ---                           document start; a second one (or "...") ends the document
//   # comment                     whole-line or after a value
//   key: scalar                   plain, "double-quoted" or 'single-quoted'
//   key: [1, 2.5, -3e-4]          a flow sequence of scalars, may continue over lines
//   key: !!opencv-matrix          an optional tag, ignored
//     rows: 4                     an indented block map below a key (nested up to 8 levels),
//     data: [ ... ]               as EuRoC's T_BS or OpenCV matrices
// Flow maps ({...}), block sequences ("- item"), block scalars (| >), anchors and aliases are
// refused. Numbers are plain scalars as strtod reads them plus YAML's .inf/-.inf/.nan.
//
// Why not cv::FileStorage: OpenCV 4.6's YAML parser loops forever on some malformed inputs
// (three found by tests/fuzz), and a parameter file must never hang a program. This parser
// reads each line once, so it ends on every input, in time linear in the file's length.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

#include "subslam/core/error.hpp"

namespace subslam {

/// One value of a parameter file: absent (empty), a scalar, a sequence of scalars, or a map.
class YamlNode {
 public:
  enum class Kind { none, scalar, sequence, map };

  Kind kind() const { return kind_; }
  bool empty() const { return kind_ == Kind::none; }
  bool is_scalar() const { return kind_ == Kind::scalar; }
  bool is_sequence() const { return kind_ == Kind::sequence; }
  bool is_map() const { return kind_ == Kind::map; }
  /// Line of the file where the value starts (1-based; 0 for an absent node).
  std::size_t line() const { return line_; }

  /// The scalar's text as written (quotes removed, escapes resolved).
  const std::string& text() const { return text_; }
  bool quoted() const { return quoted_; }
  /// An unquoted scalar that reads as a number (inf and NaN included).
  bool is_number() const { return number_.has_value(); }
  /// A number written without fraction or exponent ("500", not "500.0").
  bool is_integer() const { return is_number() && integer_; }
  double number() const { return number_.value_or(std::numeric_limits<double>::quiet_NaN()); }
  /// A scalar that is not a number (every quoted scalar is a string).
  bool is_string() const { return is_scalar() && !is_number(); }

  const std::vector<YamlNode>& items() const { return items_; }
  const std::vector<std::pair<std::string, YamlNode>>& entries() const { return entries_; }

  /// The value of `key` in a map; the empty node when absent or when this is not a map.
  const YamlNode& operator[](std::string_view key) const {
    for (const auto& [name, value] : entries_)
      if (name == key) return value;
    return none();
  }

  static const YamlNode& none() {
    static const YamlNode empty;
    return empty;
  }

 private:
  friend class YamlParser;
  Kind kind_ = Kind::none;
  std::size_t line_ = 0;
  std::string text_;
  bool quoted_ = false;
  bool integer_ = false;
  std::optional<double> number_;
  std::vector<YamlNode> items_;
  std::vector<std::pair<std::string, YamlNode>> entries_;
};

/// The parser of the subset above; `parse` returns the first document's top-level map.
class YamlParser {
 public:
  static YamlNode parse(std::string_view text, const std::string& file) {
    YamlParser p(text, file);
    return p.document();
  }

 private:
  static constexpr int max_depth = 8;

  struct Line {
    std::size_t number = 0;
    std::size_t indent = 0;
    std::string_view content;  // without indentation, trailing comment and trailing spaces
  };

  YamlParser(std::string_view text, const std::string& file) : file_(file) {
    std::size_t at = 0, number = 0;
    bool started = false;  // a "---" or a key was seen
    while (at < text.size()) {
      const std::size_t end = std::min(text.find('\n', at), text.size());
      std::string_view raw = text.substr(at, end - at);
      at = end + 1;
      ++number;
      if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
      const std::size_t indent = raw.find_first_not_of(' ');
      if (indent == std::string_view::npos) continue;
      if (raw[indent] == '\t') fail(number, "a tab in the indentation (YAML indents with spaces)");
      const std::string_view content = strip_comment(raw.substr(indent));
      if (content.empty()) continue;
      if (indent == 0 && is_marker(content, "---")) {
        if (started) break;  // the next document: only the first one is read
        started = true;
        if (content.size() > 3) fail(number, "content after '---' is not supported");
        continue;
      }
      if (indent == 0 && is_marker(content, "...")) break;
      if (content.front() == '%') {
        if (started || !lines_.empty()) fail(number, "a directive after the first key");
        continue;
      }
      started = true;
      lines_.push_back({number, indent, content});
    }
  }

  YamlNode document() {
    YamlNode root;
    root.kind_ = YamlNode::Kind::map;
    root.line_ = 1;
    if (lines_.empty()) return root;
    if (lines_.front().indent != 0)
      fail(lines_.front().number, "the first key is indented; top-level keys start in column 0");
    block_map(root, 0, 0);
    if (next_ < lines_.size()) fail(lines_[next_].number, "unexpected indentation");
    return root;
  }

  /// Reads the entries of a block map whose keys are at column `indent`.
  void block_map(YamlNode& map, std::size_t indent, int depth) {
    if (depth > max_depth) fail(lines_[next_].number, "maps nested deeper than " + std::to_string(max_depth) + " levels");
    while (next_ < lines_.size() && lines_[next_].indent == indent) {
      const Line line = lines_[next_++];
      const std::string_view c = line.content;
      if (c.front() == '-' && (c.size() == 1 || c[1] == ' '))
        fail(line.number, "block sequences ('- item') are not supported; write [a, b, c]");
      const std::size_t colon = key_end(c);
      if (colon == std::string_view::npos) fail(line.number, "expected 'key: value'");
      const std::string key(trim(c.substr(0, colon)));
      if (key.empty()) fail(line.number, "a key is empty");
      if (std::string_view("\"'[]{}&*!|>?@`,").find(key.front()) != std::string_view::npos)
        fail(line.number, "key '" + key + "' starts with a character reserved by YAML");
      if (std::any_of(map.entries_.begin(), map.entries_.end(), [&](const auto& e) { return e.first == key; }))
        fail(line.number, "duplicate key '" + key + "'");
      YamlNode value = this->value(trim(c.substr(colon + 1)), line, depth);
      map.entries_.emplace_back(key, std::move(value));
    }
  }

  YamlNode value(std::string_view v, const Line& line, int depth) {
    if (!v.empty() && v.front() == '!') {  // a tag such as !!opencv-matrix: ignored
      const std::size_t end = v.find(' ');
      v = end == std::string_view::npos ? std::string_view() : trim(v.substr(end));
    }
    YamlNode node;
    node.line_ = line.number;
    if (v.empty()) {
      // A nested block map on the following, deeper lines, or nothing (an absent value).
      if (next_ < lines_.size() && lines_[next_].indent > line.indent) {
        node.kind_ = YamlNode::Kind::map;
        block_map(node, lines_[next_].indent, depth + 1);
      }
      return node;
    }
    switch (v.front()) {
      case '[': return flow_sequence(v, line);
      case '{': fail(line.number, "flow maps ({...}) are not supported; write one 'key: value' per line");
      case '|': case '>': fail(line.number, "block scalars (| or >) are not supported");
      case '&': case '*': fail(line.number, "anchors and aliases are not supported");
      case '-':
        if (v.size() == 1 || v[1] == ' ') fail(line.number, "block sequences ('- item') are not supported");
        break;
      default: break;
    }
    std::size_t used = 0;
    node = scalar(v, line.number, used);
    if (used != v.size()) fail(line.number, "unexpected text after a quoted value");
    check_no_continuation(line);
    return node;
  }

  /// A flow sequence starting at `v`; it may continue on the following lines.
  YamlNode flow_sequence(std::string_view v, const Line& line) {
    YamlNode seq;
    seq.kind_ = YamlNode::Kind::sequence;
    seq.line_ = line.number;
    std::size_t number = line.number;
    std::string_view rest = v.substr(1);
    bool expect_item = true;  // at the start or after a comma
    for (;;) {
      rest = trim(rest);
      if (rest.empty()) {
        // Continue on the next line; it must be indented deeper than the key.
        if (next_ >= lines_.size() || lines_[next_].indent <= line.indent)
          fail(number, "a '[' sequence is not closed with ']'");
        number = lines_[next_].number;
        rest = lines_[next_++].content;
        continue;
      }
      if (rest.front() == ']') {
        if (!trim(rest.substr(1)).empty()) fail(number, "unexpected text after ']'");
        if (expect_item && !seq.items_.empty()) fail(number, "an empty item before ']'");
        check_no_continuation(line);
        return seq;
      }
      if (rest.front() == ',') {
        if (expect_item) fail(number, "an empty item in a sequence");
        expect_item = true;
        rest.remove_prefix(1);
        continue;
      }
      if (!expect_item) fail(number, "expected ',' or ']' in a sequence");
      if (rest.front() == '[' || rest.front() == '{')
        fail(number, "nested sequences and maps are not supported inside [...]");
      std::size_t used = 0;
      const std::size_t end = rest.front() == '"' || rest.front() == '\'' ? rest.size() : rest.find_first_of(",]");
      YamlNode item = scalar(rest.substr(0, end), number, used);
      seq.items_.push_back(std::move(item));
      rest.remove_prefix(used);
      expect_item = false;
    }
  }

  /// A scalar at the start of `v`: a quoted string (`used` = up to its closing quote) or a
  /// plain scalar (all of `v`).
  YamlNode scalar(std::string_view v, std::size_t number, std::size_t& used) const {
    YamlNode node;
    node.kind_ = YamlNode::Kind::scalar;
    node.line_ = number;
    if (v.front() == '"' || v.front() == '\'') {
      const char quote = v.front();
      node.quoted_ = true;
      std::size_t i = 1;
      for (; i < v.size(); ++i) {
        const char ch = v[i];
        if (ch == quote) {
          if (quote == '\'' && i + 1 < v.size() && v[i + 1] == '\'') {  // '' is a quote
            node.text_.push_back('\'');
            ++i;
            continue;
          }
          break;
        }
        if (quote == '"' && ch == '\\') {
          if (++i == v.size()) break;
          const char e = v[i];
          if (e == 'n') node.text_.push_back('\n');
          else if (e == 't') node.text_.push_back('\t');
          else if (e == '"' || e == '\\' || e == '/') node.text_.push_back(e);
          else fail(number, std::string("unsupported escape \\") + e);
          continue;
        }
        node.text_.push_back(ch);
      }
      if (i >= v.size()) fail(number, "a quoted value is not closed");
      used = i + 1;
      return node;
    }
    const std::string_view text = trim(v);
    node.text_ = std::string(text);
    used = v.size();
    parse_number(text, node);
    return node;
  }

  static void parse_number(std::string_view t, YamlNode& node) {
    std::string_view body = t;
    bool negative = false;
    if (!body.empty() && (body.front() == '+' || body.front() == '-')) {
      negative = body.front() == '-';
      body.remove_prefix(1);
    }
    if (body == ".inf" || body == ".Inf" || body == ".INF") {
      node.number_ = negative ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
      return;
    }
    if (t == ".nan" || t == ".NaN" || t == ".NAN") {
      node.number_ = std::numeric_limits<double>::quiet_NaN();
      return;
    }
    // Digits, one point and an exponent only: no hex, no "inf"/"nan" words, no leading space.
    if (body.empty() || body.find_first_not_of("0123456789.eE+-") != std::string_view::npos) return;
    if (body.front() == '+' || body.front() == '-') return;
    double value = 0.0;
    const auto [end, error] = std::from_chars(body.data(), body.data() + body.size(), value);
    if (end != body.data() + body.size()) return;
    if (error == std::errc::result_out_of_range) {
      // from_chars leaves the value unset: a negative exponent underflowed, anything else overflowed.
      const std::size_t e = body.find_first_of("eE");
      value = e != std::string_view::npos && e + 1 < body.size() && body[e + 1] == '-'
                  ? 0.0
                  : std::numeric_limits<double>::infinity();
    } else if (error != std::errc()) {
      return;
    }
    node.number_ = negative ? -value : value;
    node.integer_ = body.find_first_not_of("0123456789") == std::string_view::npos;
  }

  /// A scalar or closed sequence ends its value: deeper lines after it are not a continuation.
  void check_no_continuation(const Line& line) const {
    if (next_ < lines_.size() && lines_[next_].indent > line.indent)
      fail(lines_[next_].number, "unexpected indented line (multi-line values are not supported)");
  }

  /// The colon that ends the key: the first ':' followed by a space or the end of the line.
  static std::size_t key_end(std::string_view c) {
    for (std::size_t i = 0; i < c.size(); ++i)
      if (c[i] == ':' && (i + 1 == c.size() || c[i + 1] == ' ')) return i;
    return std::string_view::npos;
  }

  /// `s` without a trailing "# comment" (a '#' at the start or after a space, outside quotes).
  static std::string_view strip_comment(std::string_view s) {
    char quote = 0;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const char ch = s[i];
      if (quote) {
        if (ch == '\\' && quote == '"') ++i;
        else if (ch == quote) quote = 0;
      } else if ((ch == '"' || ch == '\'') && (i == 0 || std::string_view(" [,:").find(s[i - 1]) != std::string_view::npos)) {
        quote = ch;
      } else if (ch == '#' && (i == 0 || s[i - 1] == ' ')) {
        return trim(s.substr(0, i));
      }
    }
    return trim(s);
  }

  static bool is_marker(std::string_view c, std::string_view marker) {
    return c.substr(0, 3) == marker && (c.size() == 3 || c[3] == ' ');
  }

  static std::string_view trim(std::string_view s) {
    const std::size_t first = s.find_first_not_of(" \t");
    if (first == std::string_view::npos) return {};
    return s.substr(first, s.find_last_not_of(" \t") - first + 1);
  }

  [[noreturn]] void fail(std::size_t line, const std::string& message) const {
    throw Error(ErrorKind::parse, file_, line, message);
  }

  std::string file_;
  std::vector<Line> lines_;
  std::size_t next_ = 0;
};

class YamlConfig {
 public:
  /// Opens `file`; Error(io) when it does not exist, Error(parse) when it is not in the subset.
  explicit YamlConfig(const std::filesystem::path& file) : file_(file) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(file, ec))
      throw Error(ErrorKind::io, file.string(), "configuration file not found");
    std::ifstream in(file, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    if (!in && !in.eof()) throw Error(ErrorKind::io, file.string(), "cannot read");
    root_ = YamlParser::parse(text, file.string());
  }

  const std::filesystem::path& file() const { return file_; }

  /// The first document's top-level map.
  const YamlNode& root() const { return root_; }

  bool has(std::string_view key) const { return !node(key).empty(); }

  /// The raw node (empty when absent), for nested structures.
  const YamlNode& node(std::string_view key) const { return root_[key]; }

  /// The child `key` of a map node `parent` (named `parent_key` in messages); empty when
  /// absent, an Error when `parent` is not a map.
  const YamlNode& child(const YamlNode& parent, std::string_view parent_key, std::string_view key) const {
    if (!parent.is_map()) fail(parent_key, "expected a map holding '" + std::string(key) + "'");
    return parent[key];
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
    const YamlNode& n = required(key);
    if (n.is_string()) {
      const std::string& s = n.text();
      if (s == "true" || s == "True" || s == "TRUE") return true;
      if (s == "false" || s == "False" || s == "FALSE") return false;
    } else if (n.is_number()) {
      const int v = to_int(n, key);
      if (v == 0 || v == 1) return v == 1;
    }
    fail(key, "expected true/false or 0/1");
  }
  bool get_bool(std::string_view key, bool fallback) const {
    return has(key) ? get_bool(key) : fallback;
  }

  std::string get_string(std::string_view key) const {
    const YamlNode& n = required(key);
    if (!n.is_string()) fail(key, "expected a string");
    return n.text();
  }
  std::string get_string(std::string_view key, const std::string& fallback) const {
    return has(key) ? get_string(key) : fallback;
  }

  /// A sequence of numbers (`key: [1, 2, 3]`), optionally of a required length.
  std::vector<double> get_doubles(std::string_view key, std::optional<std::size_t> size = {}) const {
    return to_doubles(required(key), key, size);
  }

  /// The numbers of a sequence node (for nested nodes such as EuRoC's `T_BS: {data: [...]}`).
  std::vector<double> to_doubles(const YamlNode& n, std::string_view key,
                                 std::optional<std::size_t> size = {}) const {
    if (!n.is_sequence()) fail(key, "expected a sequence of numbers");
    std::vector<double> values;
    values.reserve(n.items().size());
    for (const YamlNode& item : n.items()) values.push_back(to_double(item, key));
    if (size && values.size() != *size)
      fail(key, "expected " + std::to_string(*size) + " numbers, found " +
                    std::to_string(values.size()));
    return values;
  }

  [[noreturn]] void fail(std::string_view key, const std::string& message) const {
    // The key's line when it is a top-level key of the file (0, no line, otherwise).
    throw Error(ErrorKind::parse, file_.string(), node(key).line(), "key '" + std::string(key) + "': " + message);
  }

 private:
  const YamlNode& required(std::string_view key) const {
    const YamlNode& n = node(key);
    if (n.empty()) fail(key, "missing");
    return n;
  }

  double to_double(const YamlNode& n, std::string_view key) const {
    if (!n.is_number()) fail(key, "expected a number");
    const double v = n.number();
    if (!std::isfinite(v)) fail(key, "expected a finite number");
    return v;
  }

  int to_int(const YamlNode& n, std::string_view key) const {
    const double v = to_double(n, key);
    if (v != std::floor(v) || std::abs(v) > 2e9) fail(key, "expected an integer");
    return static_cast<int>(v);
  }

  std::filesystem::path file_;
  YamlNode root_;
};

}  // namespace subslam
