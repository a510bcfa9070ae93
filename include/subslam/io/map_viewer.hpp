#pragma once
// A 3D map viewer as one self-contained HTML file: keyframes as camera frusta colored by
// submap, the frame trajectory, tracking and loop edges (switched-off loops dashed and dimmed),
// landmarks, the ground truth and query poses, each a layer with a checkbox; orbit, pan and
// zoom with the mouse; the run's figures in a legend. Open it in any browser, offline.
//
//   subslam::ViewerInput view;                       // or subslam::viewer_input(map, alignment)
//   view.keyframes = camera_to_world_poses;          view.keyframe_submaps = submap_of_each;
//   view.trajectory = frame_positions;               view.landmarks = world_points;
//   view.figures = {{"keyframes", "23"}, {"ATE (Sim3)", "0.031 m"}};
//   subslam::write_viewer("map.html", view).bytes;
//
// The WebGL is written by hand, inline: no library to vendor or fetch (the file opens without a
// network), a page of code instead of a framework, and full control over what is drawn. The
// geometry travels as base64 little-endian Float32 arrays (4 bytes per number, a third more in
// base64), and landmarks above ViewerOptions::max_landmarks are decimated with a fixed stride so
// that a map of 10 000 keyframes and a million landmarks stays interactive (docs/viewer.md).
// Non-finite poses and points are left out, never written as NaN.

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "subslam/core/se3.hpp"
#include "subslam/core/types.hpp"
#include "subslam/io/text.hpp"

namespace subslam {

/// A graph edge between two positions of the viewer's world.
struct ViewerEdge {
  Vector3 from = Vector3::Zero();
  Vector3 to = Vector3::Zero();
  bool loop = false;  ///< a loop edge, else a tracking edge
  bool on = true;     ///< false: a loop its switch turned off (drawn dashed and dimmed)
};

/// Everything the viewer draws, in one world frame (align the estimate onto the ground truth
/// before, as the ATE did, when both are given).
struct ViewerInput {
  std::string title = "subslam map";
  std::vector<SE3> keyframes;                ///< camera-to-world poses, drawn as frusta
  std::vector<std::size_t> keyframe_submaps;  ///< one per keyframe (its frustum's color), or empty
  std::vector<Vector3> trajectory;           ///< every frame's position, in time order
  std::vector<ViewerEdge> edges;
  std::vector<Vector3> landmarks;
  std::vector<Vector3> ground_truth;         ///< positions in time order
  std::vector<SE3> queries;                  ///< e.g. relocalized images: frusta of their own color
  /// Legend rows (name, value), e.g. {"keyframes", "23"}, {"ATE (Sim3)", "0.031 m"}.
  std::vector<std::pair<std::string, std::string>> figures;
};

struct ViewerOptions {
  /// Landmarks above this count are decimated to every k-th one (k the smallest stride that
  /// keeps at most this many): a browser draws 200 000 points at interactive rates in software.
  std::size_t max_landmarks = 200'000;
};

/// What the file holds.
struct ViewerReport {
  std::size_t bytes = 0;
  std::size_t keyframes = 0;
  std::size_t landmarks = 0;       ///< written, after decimation
  std::size_t landmark_stride = 1;  ///< every landmark_stride-th finite landmark was written
  std::size_t skipped = 0;         ///< poses, points and edges left out for a non-finite value
};

namespace detail {

/// Float32 numbers, packed little-endian and base64-encoded (what the page's `floats` decodes).
class ViewerFloats {
 public:
  void add(double value) {
    const auto bits = std::bit_cast<std::uint32_t>(static_cast<float>(value));
    for (int shift = 0; shift < 32; shift += 8) bytes_.push_back(static_cast<unsigned char>(bits >> shift));
  }
  void add(const Vector3& p) {
    for (int k = 0; k < 3; ++k) add(p[k]);
  }
  /// Position, then the rotation's columns (the camera's x, y and z axes in the world).
  void add(const SE3& pose) {
    add(pose.translation());
    const Matrix3 r = pose.so3().matrix();
    for (int k = 0; k < 3; ++k) add(Vector3(r.col(k)));
  }
  std::size_t size() const { return bytes_.size() / 4; }  ///< numbers added
  std::string base64() const {
    static constexpr char alphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    out.reserve((bytes_.size() + 2) / 3 * 4);
    for (std::size_t i = 0; i < bytes_.size(); i += 3) {
      const std::size_t n = std::min<std::size_t>(3, bytes_.size() - i);
      std::uint32_t chunk = 0;
      for (std::size_t k = 0; k < 3; ++k) chunk = chunk << 8 | (k < n ? bytes_[i + k] : 0u);
      for (std::size_t k = 0; k < 4; ++k)
        out.push_back(k <= n ? alphabet[(chunk >> (18 - 6 * k)) & 63] : '=');
    }
    return out;
  }

 private:
  std::vector<unsigned char> bytes_;
};

inline std::string html_escaped(std::string_view text) {
  std::string out;
  for (const char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// The page's script: decodes VIEWER_DATA, builds one buffer per layer, draws with a single
// shader (per-vertex color, or one color per layer), and in "#selftest" mode reads the first
// frame back and writes a result line into the DOM and the title for a headless browser.
inline constexpr std::string_view viewer_script = R"JS(
"use strict";
const selftest = location.hash === "#selftest";
function report(line) { document.getElementById("selftest").textContent = line; document.title = line; }
function floats(b64) {
  const s = atob(b64), bytes = new Uint8Array(s.length);
  for (let i = 0; i < s.length; ++i) bytes[i] = s.charCodeAt(i);
  return new Float32Array(bytes.buffer);
}
const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const unit = (a) => { const n = Math.hypot(...a) || 1; return [a[0] / n, a[1] / n, a[2] / n]; };
const palette = [[0.12, 0.47, 0.71], [1, 0.5, 0.05], [0.17, 0.63, 0.17], [0.84, 0.15, 0.16], [0.58, 0.4, 0.74],
  [0.55, 0.34, 0.29], [0.89, 0.47, 0.76], [0.74, 0.74, 0.13], [0.09, 0.75, 0.81], [0.4, 0.4, 0.4]];
const background = [0.98, 0.98, 0.98];

function start() {
  const D = VIEWER_DATA, canvas = document.getElementById("view");
  const gl = canvas.getContext("webgl", { antialias: true, preserveDrawingBuffer: true });
  if (!gl) throw new Error("WebGL is not available in this browser");
  const program = gl.createProgram();
  for (const [type, source] of [[gl.VERTEX_SHADER,
    "attribute vec3 p; attribute vec3 c; uniform mat4 m; uniform float size; varying vec3 v;" +
    "void main() { gl_Position = m * vec4(p, 1.0); gl_PointSize = size; v = c; }"], [gl.FRAGMENT_SHADER,
    "precision mediump float; varying vec3 v; void main() { gl_FragColor = vec4(v, 1.0); }"]]) {
    const shader = gl.createShader(type);
    gl.shaderSource(shader, source);
    gl.compileShader(shader);
    if (!gl.getShaderParameter(shader, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(shader));
    gl.attachShader(program, shader);
  }
  gl.linkProgram(program);
  if (!gl.getProgramParameter(program, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(program));
  gl.useProgram(program);
  const position = gl.getAttribLocation(program, "p"), color = gl.getAttribLocation(program, "c");
  const matrix = gl.getUniformLocation(program, "m"), pointSize = gl.getUniformLocation(program, "size");
  function buffer(array) {
    const b = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, b);
    gl.bufferData(gl.ARRAY_BUFFER, array, gl.STATIC_DRAW);
    return b;
  }

  const keyframes = floats(D.keyframes), submaps = floats(D.submaps), queries = floats(D.queries);
  const trajectory = floats(D.trajectory), truth = floats(D.ground_truth), landmarks = floats(D.landmarks);
  // The scene's box from the poses (landmarks only when there are none: far outliers would
  // shrink the trajectory to a dot).
  const lo = [Infinity, Infinity, Infinity], hi = [-Infinity, -Infinity, -Infinity];
  const grow = (a, stride) => { for (let i = 0; i < a.length; i += stride) for (let k = 0; k < 3; ++k) {
    lo[k] = Math.min(lo[k], a[i + k]); hi[k] = Math.max(hi[k], a[i + k]); } };
  grow(keyframes, 12); grow(queries, 12); grow(trajectory, 3); grow(truth, 3);
  if (lo[0] > hi[0]) grow(landmarks, 3);
  if (lo[0] > hi[0]) { lo.fill(-1); hi.fill(1); }
  const extent = sub(hi, lo), diagonal = Math.hypot(...extent) || 1;

  // A frustum: the apex joined to the four corners of an image plane at depth s (4:3).
  const s = 0.04 * diagonal, corners = [[-0.5, -0.375], [0.5, -0.375], [0.5, 0.375], [-0.5, 0.375]];
  function frusta(poses, colorOf) {
    const n = poses.length / 12, p = new Float32Array(48 * n), c = new Float32Array(48 * n);
    let v = 0;
    for (let i = 0; i < n; ++i) {
      const o = 12 * i, point = (k) => k < 0 ? [poses[o], poses[o + 1], poses[o + 2]] : [0, 1, 2].map((j) =>
        poses[o + j] + s * (corners[k][0] * poses[o + 3 + j] + corners[k][1] * poses[o + 6 + j] + poses[o + 9 + j]));
      const rgb = colorOf(i);
      for (const [a, b] of [[-1, 0], [-1, 1], [-1, 2], [-1, 3], [0, 1], [1, 2], [2, 3], [3, 0]])
        for (const end of [point(a), point(b)]) { p.set(end, 3 * v); c.set(rgb, 3 * v); ++v; }
    }
    return { positions: p, colors: c, items: n };
  }
  // Switched-off loops dashed: every other twelfth of the segment.
  function dashed(segments) {
    const out = [];
    for (let i = 0; i < segments.length; i += 6)
      for (let k = 0; k < 12; k += 2)
        for (const t of [k / 12, (k + 1) / 12])
          for (let j = 0; j < 3; ++j) out.push(segments[i + j] + t * (segments[i + 3 + j] - segments[i + j]));
    return new Float32Array(out);
  }
  const loopsOff = floats(D.loops_off);
  const layers = [
    { name: "keyframes", mode: gl.LINES, swatch: palette[0], ...frusta(keyframes, (i) => palette[submaps[i] % palette.length]) },
    { name: "trajectory", mode: gl.LINE_STRIP, color: [0.15, 0.15, 0.2], positions: trajectory, items: trajectory.length / 3 },
    { name: "tracking edges", mode: gl.LINES, color: [0.6, 0.7, 0.85], positions: floats(D.tracking), items: D.counts.tracking_edges },
    { name: "loops", mode: gl.LINES, color: [0.85, 0.1, 0.1], positions: floats(D.loops), items: D.counts.loops },
    { name: "loops switched off", mode: gl.LINES, color: [0.95, 0.7, 0.7], positions: dashed(loopsOff), items: D.counts.loops_off },
    { name: "landmarks", mode: gl.POINTS, color: [0.45, 0.45, 0.5], positions: landmarks, items: landmarks.length / 3 },
    { name: "ground truth", mode: gl.LINE_STRIP, color: [0.55, 0.75, 0.35], positions: truth, items: truth.length / 3 },
    { name: "queries", mode: gl.LINES, swatch: [0.8, 0, 0.8], ...frusta(queries, () => [0.8, 0, 0.8]) },
  ].filter((layer) => layer.items > 0);
  const list = document.getElementById("layers");
  for (const layer of layers) {
    layer.on = true;
    layer.count = layer.positions.length / 3;
    layer.positions = buffer(layer.positions);
    if (layer.colors) layer.colors = buffer(layer.colors);
    const label = document.createElement("label"), box = document.createElement("input"), swatch = document.createElement("span");
    box.type = "checkbox"; box.checked = true;
    box.onchange = () => { layer.on = box.checked; redraw(); };
    swatch.className = "swatch";
    swatch.style.background = "rgb(" + (layer.swatch || layer.color).map((x) => Math.round(255 * x)).join(",") + ")";
    label.append(box, swatch, layer.name + " (" + layer.items + ")");
    list.append(label);
  }

  // Orbit about `target` around the up axis: the axis of least extent (most maps are flatter
  // than wide), pointing against y when that is it (camera and KITTI frames have y down).
  const upAxis = extent.indexOf(Math.min(...extent)), up = [0, 0, 0];
  up[upAxis] = upAxis === 1 ? -1 : 1;
  const across = [0, 0, 0]; across[(upAxis + 1) % 3] = 1;
  const side = cross(up, across);
  const view = { target: [0, 1, 2].map((k) => (lo[k] + hi[k]) / 2), distance: 1.2 * diagonal, yaw: 0.6, pitch: 0.7 };
  let right = [1, 0, 0], screenUp = [0, 1, 0];
  function transform() {
    const w = [0, 1, 2].map((k) => Math.cos(view.pitch) * (Math.cos(view.yaw) * across[k] + Math.sin(view.yaw) * side[k]) + Math.sin(view.pitch) * up[k]);
    const eye = view.target.map((x, k) => x + view.distance * w[k]);
    right = unit(cross(up, w)); screenUp = cross(w, right);
    // Far enough for the landmarks of a submap at another scale than the aligned one.
    const near = view.distance / 100, far = 100 * (view.distance + diagonal), f = 1 / Math.tan(Math.PI / 8);
    const aspect = canvas.width / canvas.height;
    const rows = [right, screenUp, w];
    const m = new Float32Array(16);  // projection * view, column-major
    const projection = [[f / aspect, 0, 0, 0], [0, f, 0, 0], [0, 0, (far + near) / (near - far), 2 * far * near / (near - far)], [0, 0, -1, 0]];
    const viewRows = rows.map((r) => [...r, -dot(r, eye)]).concat([[0, 0, 0, 1]]);
    for (let i = 0; i < 4; ++i) for (let j = 0; j < 4; ++j)
      m[4 * j + i] = [0, 1, 2, 3].reduce((sum, k) => sum + projection[i][k] * viewRows[k][j], 0);
    return m;
  }
  function draw() {
    const ratio = window.devicePixelRatio || 1;
    canvas.width = Math.round(canvas.clientWidth * ratio); canvas.height = Math.round(canvas.clientHeight * ratio);
    gl.viewport(0, 0, canvas.width, canvas.height);
    gl.clearColor(...background, 1);
    gl.clear(gl.COLOR_BUFFER_BIT | gl.DEPTH_BUFFER_BIT);
    gl.enable(gl.DEPTH_TEST);
    gl.uniformMatrix4fv(matrix, false, transform());
    gl.uniform1f(pointSize, 2 * ratio);
    gl.enableVertexAttribArray(position);
    for (const layer of layers.filter((l) => l.on)) {
      gl.bindBuffer(gl.ARRAY_BUFFER, layer.positions);
      gl.vertexAttribPointer(position, 3, gl.FLOAT, false, 0, 0);
      if (layer.colors) {
        gl.enableVertexAttribArray(color);
        gl.bindBuffer(gl.ARRAY_BUFFER, layer.colors);
        gl.vertexAttribPointer(color, 3, gl.FLOAT, false, 0, 0);
      } else {
        gl.disableVertexAttribArray(color);
        gl.vertexAttrib3fv(color, layer.color);
      }
      gl.drawArrays(layer.mode, 0, layer.count);
    }
  }
  let pending = false;
  function redraw() {
    if (!pending) { pending = true; requestAnimationFrame(() => { pending = false; draw(); }); }
  }
  let drag = null;
  canvas.addEventListener("mousedown", (e) => { drag = { x: e.clientX, y: e.clientY, pan: e.button !== 0 || e.shiftKey }; e.preventDefault(); });
  canvas.addEventListener("contextmenu", (e) => e.preventDefault());
  window.addEventListener("mouseup", () => { drag = null; });
  window.addEventListener("mousemove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) {
      const perPixel = 2 * view.distance * Math.tan(Math.PI / 8) / canvas.clientHeight;
      view.target = view.target.map((x, k) => x - perPixel * (dx * right[k] - dy * screenUp[k]));
    } else {
      view.yaw -= 0.01 * dx;
      view.pitch = Math.max(-1.55, Math.min(1.55, view.pitch + 0.01 * dy));
    }
    redraw();
  });
  canvas.addEventListener("wheel", (e) => { e.preventDefault(); view.distance *= Math.exp(0.001 * e.deltaY); redraw(); }, { passive: false });
  window.addEventListener("resize", redraw);

  draw();
  if (!selftest) return;
  const pixels = new Uint8Array(4 * canvas.width * canvas.height);
  gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  const milliseconds = performance.now();
  const clear = background.map((x) => Math.round(255 * x));
  let drawn = 0;
  for (let i = 0; i < pixels.length; i += 4)
    if (Math.abs(pixels[i] - clear[0]) + Math.abs(pixels[i + 1] - clear[1]) + Math.abs(pixels[i + 2] - clear[2]) > 12) ++drawn;
  return { drawn, milliseconds };
}

let result = null;
try {
  result = start();
} catch (e) {
  viewerErrors.push(String(e && e.message || e));
}
if (selftest)
  report("selftest keyframes=" + VIEWER_DATA.counts.keyframes + " drawn_pixels=" + (result ? result.drawn : 0) +
    " first_frame_ms=" + (result ? result.milliseconds.toFixed(0) : -1) + " errors=" + viewerErrors.length +
    (viewerErrors.length ? " " + viewerErrors.join(" | ") : ""));
)JS";

inline constexpr std::string_view viewer_style = R"CSS(
html, body { margin: 0; height: 100%; overflow: hidden; font: 13px sans-serif; color: #222; }
#view { width: 100%; height: 100%; display: block; cursor: grab; }
#legend { position: absolute; top: 8px; left: 8px; background: rgba(255,255,255,0.88); padding: 6px 10px;
  border: 1px solid #ccc; border-radius: 4px; max-width: 320px; }
#legend h1 { font-size: 14px; margin: 0 0 4px; }
#legend th { text-align: left; font-weight: normal; color: #555; padding-right: 10px; }
#legend label { display: block; white-space: nowrap; }
.swatch { display: inline-block; width: 10px; height: 10px; margin: 0 5px 0 2px; }
.note { color: #666; margin: 4px 0 0; }
#selftest { display: none; }
)CSS";

}  // namespace detail

/// Writes `input` as a self-contained HTML viewer to `path`, atomically. An unwritable path is
/// an Error(io) naming it; non-finite poses, points and edges are skipped (counted in the report).
inline ViewerReport write_viewer(const std::filesystem::path& path, const ViewerInput& input,
                                 const ViewerOptions& options = {}) {
  ViewerReport report;
  const auto finite = [&](const auto&... values) {
    const bool ok = (values.allFinite() && ...);
    if (!ok) ++report.skipped;
    return ok;
  };
  const auto finite_pose = [&](const SE3& pose) {
    if (!pose.is_finite()) ++report.skipped;
    return pose.is_finite();
  };
  detail::ViewerFloats keyframes, submaps, trajectory, tracking, loops, loops_off, landmarks, ground_truth, queries;
  for (std::size_t i = 0; i < input.keyframes.size(); ++i) {
    if (!finite_pose(input.keyframes[i])) continue;
    keyframes.add(input.keyframes[i]);
    submaps.add(i < input.keyframe_submaps.size() ? static_cast<double>(input.keyframe_submaps[i]) : 0.0);
  }
  for (const Vector3& p : input.trajectory)
    if (finite(p)) trajectory.add(p);
  for (const ViewerEdge& e : input.edges) {
    if (!finite(e.from, e.to)) continue;
    detail::ViewerFloats& layer = !e.loop ? tracking : e.on ? loops : loops_off;
    layer.add(e.from);
    layer.add(e.to);
  }
  const auto finite_landmarks = static_cast<std::size_t>(
      std::count_if(input.landmarks.begin(), input.landmarks.end(), [](const Vector3& p) { return p.allFinite(); }));
  report.skipped += input.landmarks.size() - finite_landmarks;
  const std::size_t cap = std::max<std::size_t>(1, options.max_landmarks);
  report.landmark_stride = finite_landmarks > cap ? (finite_landmarks + cap - 1) / cap : 1;
  std::size_t finite_index = 0;
  for (const Vector3& p : input.landmarks)
    if (p.allFinite() && finite_index++ % report.landmark_stride == 0) landmarks.add(p);
  for (const Vector3& p : input.ground_truth)
    if (finite(p)) ground_truth.add(p);
  for (const SE3& pose : input.queries)
    if (finite_pose(pose)) queries.add(pose);
  report.keyframes = keyframes.size() / 12;
  report.landmarks = landmarks.size() / 3;

  std::string html;
  html += "<!doctype html>\n<html><head><meta charset=\"utf-8\"><title>" + detail::html_escaped(input.title) +
          "</title>\n<style>";
  html += detail::viewer_style;
  // Registered first, so that an error anywhere in the page (even a parse error of the viewer
  // script) is kept and the self-test can report it.
  html += "</style>\n<script>window.viewerErrors = []; window.onerror = (message) => { viewerErrors.push(String(message)); };</script>\n"
          "</head><body>\n<canvas id=\"view\"></canvas>\n<div id=\"legend\"><h1>" +
          detail::html_escaped(input.title) + "</h1>\n<table>\n";
  for (const auto& [name, value] : input.figures)
    html += "<tr><th>" + detail::html_escaped(name) + "</th><td>" + detail::html_escaped(value) + "</td></tr>\n";
  html += "</table>\n<div id=\"layers\"></div>\n";
  if (report.landmark_stride > 1)
    html += "<p class=\"note\">landmarks: 1 in " + std::to_string(report.landmark_stride) + " of " +
            std::to_string(finite_landmarks) + " shown</p>\n";
  html += "<p class=\"note\">drag: orbit, right or shift drag: pan, wheel: zoom</p></div>\n<pre id=\"selftest\"></pre>\n";
  const auto count = [](const char* name, std::size_t n) {
    // Appended piece by piece: GCC 12 warns (-Wrestrict, falsely) on "\"" + std::string.
    std::string field(1, '"');
    return field.append(name).append("\": ").append(std::to_string(n));
  };
  html += "<script>const VIEWER_DATA = {\"counts\": {" + count("keyframes", report.keyframes) + ", " +
          count("frames", trajectory.size() / 3) + ", " + count("tracking_edges", tracking.size() / 6) + ", " +
          count("loops", loops.size() / 6) + ", " + count("loops_off", loops_off.size() / 6) + ", " +
          count("landmarks", report.landmarks) + ", " + count("ground_truth", ground_truth.size() / 3) + ", " +
          count("queries", queries.size() / 12) + "}";
  const std::pair<const char*, const detail::ViewerFloats*> arrays[] = {
      {"keyframes", &keyframes}, {"submaps", &submaps},   {"trajectory", &trajectory},
      {"tracking", &tracking},   {"loops", &loops},       {"loops_off", &loops_off},
      {"landmarks", &landmarks}, {"ground_truth", &ground_truth}, {"queries", &queries}};
  for (const auto& [name, floats] : arrays) html += std::string(",\n\"") + name + "\": \"" + floats->base64() + '"';
  html += "};</script>\n<script>";
  html += detail::viewer_script;
  html += "</script>\n</body></html>\n";
  detail::write_file_atomically(path, html);
  report.bytes = html.size();
  return report;
}

}  // namespace subslam
