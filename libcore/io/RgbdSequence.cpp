#include "io/RgbdSequence.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include <Eigen/Dense>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "base/Error.h"
#include "base/Files.h"
#include "base/Json.h"
#include "base/Log.h"
#include "image/Colorize.h"
#include "image/ContactSheet.h"
#include "io/JointTrack.h"
#include "io/PngIO.h"

namespace simulcap {

namespace rgbd_layout {
std::string depthFile(int frame) { return "depth/" + frameFileName(frame, ".png"); }
std::string colorFile(int frame) { return "color/" + frameFileName(frame, ".png"); }
std::string referenceDir(const std::string& name) { return "reference/" + name; }
std::string gtLabelFile(int frame) { return "gt/labels/" + frameFileName(frame, ".png"); }
std::string gtMeshFile(int frame, const std::string& part) {
  return "gt/mesh/" + frameFileName(frame, "") + "/" + part + ".ply";
}
}  // namespace rgbd_layout

namespace {

const char* const kCameraKeys[] = {"width", "height", "fx", "fy", "cx", "cy", "depth_scale", "fps"};
constexpr const char* kTransformKey = "T_main_from_cam";

std::string sizeText(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }
std::string sizeText(const cv::Mat& m) { return sizeText(m.cols, m.rows); }

/// @brief Last component of @p dir, also for "a/b/" and ".".
std::string displayName(const fs::path& dir) {
  const fs::path p = fs::absolute(dir).lexically_normal();
  const fs::path name = p.has_filename() ? p.filename() : p.parent_path().filename();
  return name.empty() ? dir.string() : name.string();
}

bool isHidden(const fs::path& p) {
  const std::string n = p.filename().string();
  return !n.empty() && n[0] == '.';
}

/// @brief Frame number of a file called exactly frameFileName(i, ext), else -1.
int frameNumber(const fs::path& p, const std::string& ext) {
  const std::string name = p.filename().string();
  if (name.size() <= ext.size() || name.compare(name.size() - ext.size(), ext.size(), ext) != 0) {
    return -1;
  }
  const std::string stem = name.substr(0, name.size() - ext.size());
  int value = -1;
  const auto [ptr, ec] = std::from_chars(stem.data(), stem.data() + stem.size(), value);
  if (ec != std::errc() || ptr != stem.data() + stem.size() || value < 0) return -1;
  return frameFileName(value, ext) == name ? value : -1;
}

/// @brief Number of frames in @p dir, whose files must be %06d<ext> numbered 0..n-1 (a gap
/// is an InputError naming the first missing file). Hidden files are ignored, and so are
/// files of another extension; a misnamed file of this extension is an error.
int countFrames(const fs::path& dir, const std::string& ext, bool directories = false) {
  requireDirectory(dir, "frame folder");
  std::vector<int> frames;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (isHidden(entry.path())) continue;
    if (directories != entry.is_directory()) continue;
    if (!directories && entry.path().extension() != ext) continue;
    const int n = frameNumber(entry.path(), ext);
    if (n < 0) {
      throw InputError(entry.path(), std::string("is not named like a frame (expected %06d") + ext +
                                         ", e.g. " + frameFileName(0, ext) + ")");
    }
    frames.push_back(n);
  }
  if (frames.empty())
    throw InputError(dir, "holds no frames (expected " + frameFileName(0, ext) + ")");
  std::sort(frames.begin(), frames.end());
  for (int k = 0; k < static_cast<int>(frames.size()); ++k) {
    if (frames[k] != k) {
      throw InputError(dir / frameFileName(k, ext),
                       "frame is missing: frames must be numbered contiguously from " +
                           frameFileName(0, ext) + " (the folder has " +
                           std::to_string(frames.size()) + " frames, the last is " +
                           frameFileName(frames.back(), ext) + ")");
    }
  }
  return static_cast<int>(frames.size());
}

/// @brief Checks that @p dir holds exactly frames 0..expected-1 (as countFrames) and names
/// the first missing or extra file otherwise.
void requireFrames(const fs::path& dir, int expected, const std::string& ext,
                   const std::string& against, bool directories = false) {
  const int n = countFrames(dir, ext, directories);
  if (n < expected) {
    throw InputError(dir / frameFileName(n, ext),
                     "frame is missing (" + against + " has " + std::to_string(expected) +
                         " frames, this folder " + std::to_string(n) + ")");
  }
  if (n > expected) {
    throw InputError(dir / frameFileName(expected, ext), "extra frame (" + against + " has only " +
                                                             std::to_string(expected) + " frames)");
  }
}

Eigen::Matrix4d parseTransform(const OrderedJson& j, const fs::path& file) {
  const auto values = jsonField<std::vector<double>>(j, kTransformKey, file);
  if (values.size() != 16) {
    throw InputError(file, std::string(kTransformKey) +
                               " must hold 16 numbers (row-major 4x4), found " +
                               std::to_string(values.size()));
  }
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) T(r, c) = values[4 * r + c];
  }
  if (!T.allFinite())
    throw InputError(file, std::string(kTransformKey) + " has non-finite numbers");
  const Eigen::RowVector4d lastRow(0, 0, 0, 1);
  if ((T.row(3) - lastRow).cwiseAbs().maxCoeff() > 1e-6) {
    throw InputError(file, std::string(kTransformKey) +
                               " is not a rigid transform: its last row must be 0 0 0 1");
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orthoError = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthoError > 1e-4 || R.determinant() < 0) {
    std::ostringstream msg;
    msg << kTransformKey << " is not a rigid transform: its rotation is not orthonormal with "
        << "determinant +1 (max |R^T R - I| = " << orthoError << ", det = " << R.determinant()
        << ")";
    throw InputError(file, msg.str());
  }
  return T;
}

std::vector<double> readTimestamps(const fs::path& file, int frames) {
  std::istringstream in(readTextFile(file));
  std::vector<double> t;
  std::string line;
  for (int lineNo = 1; std::getline(in, line); ++lineNo) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const auto last = line.find_last_not_of(" \t\r");
    const std::string text = line.substr(first, last - first + 1);
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end != text.c_str() + text.size() || !std::isfinite(v)) {
      throw InputError(file, "line " + std::to_string(lineNo) +
                                 ": expected one time in seconds, found \"" + text + "\"");
    }
    if (!t.empty() && !(v > t.back())) {
      throw InputError(file,
                       "line " + std::to_string(lineNo) + ": time " + text +
                           " is not after the previous one (times must be strictly increasing)");
    }
    t.push_back(v);
  }
  if (static_cast<int>(t.size()) != frames) {
    throw InputError(file, "holds " + std::to_string(t.size()) + " times but the sequence has " +
                               std::to_string(frames) + " frames");
  }
  return t;
}

std::optional<FrameRange> parseRange(const OrderedJson& j, const char* key, int frames,
                                     const fs::path& file) {
  if (!j.contains(key)) return std::nullopt;
  const OrderedJson& v = j[key];
  if (!v.is_array() || v.size() != 2 || !v[0].is_number_integer() || !v[1].is_number_integer()) {
    throw InputError(file, std::string("\"") + key + "\" must be [first, end) as two integers");
  }
  const FrameRange r{v[0].get<int>(), v[1].get<int>()};
  if (r.first < 0 || r.first >= r.end || r.end > frames) {
    throw InputError(file, std::string("\"") + key + "\" = [" + std::to_string(r.first) + ", " +
                               std::to_string(r.end) + ") is not a range within the " +
                               std::to_string(frames) +
                               " frames (need 0 <= first < end <= " + std::to_string(frames) + ")");
  }
  return r;
}

void imwriteOrThrow(const fs::path& path, const cv::Mat& image) {
  if (!cv::imwrite(path.string(), image, {cv::IMWRITE_PNG_COMPRESSION, 3})) {
    throw std::runtime_error("cannot write PNG " + path.string());
  }
}

OrderedJson cameraJson(const CameraInfo& c) {
  OrderedJson j;
  j["width"] = c.intrinsics.width;
  j["height"] = c.intrinsics.height;
  j["fx"] = c.intrinsics.fx;
  j["fy"] = c.intrinsics.fy;
  j["cx"] = c.intrinsics.cx;
  j["cy"] = c.intrinsics.cy;
  j["depth_scale"] = c.depthScale;
  j["fps"] = c.fps;
  if (c.T_main_from_cam) {
    std::vector<double> v;
    for (int r = 0; r < 4; ++r) {
      for (int col = 0; col < 4; ++col) v.push_back((*c.T_main_from_cam)(r, col));
    }
    j[kTransformKey] = v;
  }
  return j;
}

void checkImage(const cv::Mat& m, int type, const CameraInfo& c, const char* what) {
  if (m.type() != type || m.cols != c.intrinsics.width || m.rows != c.intrinsics.height) {
    throw std::invalid_argument(std::string("RgbdSequenceWriter: ") + what + " must be " +
                                sizeText(c.intrinsics.width, c.intrinsics.height) +
                                " of the documented type, got " + sizeText(m) + " type " +
                                std::to_string(m.type()));
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------
// camera.json

CameraInfo readCameraJson(const fs::path& file, bool reference) {
  const OrderedJson j = readJsonFile(file);
  if (!j.is_object()) throw InputError(file, "must hold a JSON object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const bool known = std::find(std::begin(kCameraKeys), std::end(kCameraKeys), it.key()) !=
                           std::end(kCameraKeys) ||
                       it.key() == kTransformKey;
    if (!known) {
      throw InputError(file, "unknown field \"" + it.key() +
                                 "\" (allowed: width, height, fx, fy, cx, cy, depth_scale, fps" +
                                 (reference ? ", T_main_from_cam)" : ")"));
    }
  }
  CameraInfo c;
  c.intrinsics.width = jsonField<int>(j, "width", file);
  c.intrinsics.height = jsonField<int>(j, "height", file);
  c.intrinsics.fx = jsonField<double>(j, "fx", file);
  c.intrinsics.fy = jsonField<double>(j, "fy", file);
  c.intrinsics.cx = jsonField<double>(j, "cx", file);
  c.intrinsics.cy = jsonField<double>(j, "cy", file);
  c.depthScale = jsonField<double>(j, "depth_scale", file);
  c.fps = jsonField<double>(j, "fps", file);
  if (const std::string p = c.intrinsics.problem(); !p.empty()) throw InputError(file, p);
  if (!(c.depthScale > 0)) throw InputError(file, "depth_scale must be positive (units per metre)");
  if (!(c.fps > 0)) throw InputError(file, "fps must be positive");
  if (reference) {
    c.T_main_from_cam = parseTransform(j, file);
  } else if (j.contains(kTransformKey)) {
    throw InputError(file, std::string(kTransformKey) +
                               " belongs in reference/<name>/camera.json, not the main camera");
  }
  return c;
}

void writeCameraJson(const fs::path& file, const CameraInfo& camera) {
  writeTextFile(file, cameraJson(camera).dump(2) + "\n");
}

// ---------------------------------------------------------------------------------------
// RgbdStream

fs::path RgbdStream::depthPath(int frame) const { return dir_ / rgbd_layout::depthFile(frame); }
fs::path RgbdStream::colorPath(int frame) const { return dir_ / rgbd_layout::colorFile(frame); }

void RgbdStream::checkFrame(int frame) const {
  if (frame < 0 || frame >= frames_) {
    throw std::out_of_range("frame " + std::to_string(frame) + " outside [0, " +
                            std::to_string(frames_) + ") of " + dir_.string());
  }
}

cv::Mat RgbdStream::readDepth(int frame) const {
  checkFrame(frame);
  const fs::path path = depthPath(frame);
  cv::Mat depth = readDepthPng(path);
  const PinholeCamera& k = camera_.intrinsics;
  if (depth.cols != k.width || depth.rows != k.height) {
    throw InputError(path, "depth is " + sizeText(depth) + " but " +
                               (dir_ / rgbd_layout::kCamera).string() + " says " +
                               sizeText(k.width, k.height));
  }
  if (cv::countNonZero(depth) == 0) throw InputError(path, "no valid depth pixel (all zero)");
  return depth;
}

cv::Mat RgbdStream::readDepthMetres(int frame) const {
  cv::Mat metres;
  readDepth(frame).convertTo(metres, CV_32F, 1.0 / camera_.depthScale);
  return metres;
}

cv::Mat RgbdStream::readColor(int frame) const {
  checkFrame(frame);
  if (!hasColor_) throw std::logic_error("camera " + name_ + " has no colour frames");
  const fs::path path = colorPath(frame);
  cv::Mat color = readColorPng(path);
  const PinholeCamera& k = camera_.intrinsics;
  if (color.cols != k.width || color.rows != k.height) {
    throw InputError(path, "colour/depth size mismatch: colour is " + sizeText(color) +
                               ", depth is " + sizeText(k.width, k.height) + " (camera.json)");
  }
  return color;
}

// ---------------------------------------------------------------------------------------
// RgbdSequence

RgbdStream RgbdStream::open(const fs::path& dir, std::string name, bool reference,
                            int expectedFrames) {
  RgbdStream s;
  s.dir_ = dir;
  s.name_ = std::move(name);
  requireFile(dir / rgbd_layout::kCamera, "camera.json");
  s.camera_ = readCameraJson(dir / rgbd_layout::kCamera, reference);
  if (expectedFrames < 0) {
    s.frames_ = countFrames(dir / "depth", ".png");
  } else {
    requireFrames(dir / "depth", expectedFrames, ".png", "the main camera's depth/");
    s.frames_ = expectedFrames;
  }
  s.hasColor_ = fs::exists(dir / "color");
  if (!reference && !s.hasColor_) throw InputError(dir / "color", "colour folder is missing");
  if (s.hasColor_) requireFrames(dir / "color", s.frames_, ".png", (dir / "depth").string());
  return s;
}

RgbdSequence RgbdSequence::open(const fs::path& dir) {
  requireDirectory(dir, "sequence folder");
  RgbdSequence seq;
  seq.main_ = RgbdStream::open(dir, "main", false, -1);
  const int n = seq.frameCount();

  if (const fs::path t = dir / rgbd_layout::kTimestamps; fs::exists(t)) {
    seq.timestamps_ = readTimestamps(t, n);
  }

  if (const fs::path s = dir / rgbd_layout::kSequence; fs::exists(s)) {
    const OrderedJson j = readJsonFile(s);
    if (!j.is_object()) throw InputError(s, "must hold a JSON object");
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it.key() != "turnaround" && it.key() != "performance") {
        logWarning(s.string() + ": ignoring unknown field \"" + it.key() + "\"");
      }
    }
    seq.turnaround_ = parseRange(j, "turnaround", n, s);
    seq.performance_ = parseRange(j, "performance", n, s);
  }

  if (const fs::path r = dir / "reference"; fs::exists(r)) {
    requireDirectory(r, "reference camera folder");
    std::vector<fs::path> dirs;
    for (const auto& e : fs::directory_iterator(r)) {
      if (e.is_directory() && !isHidden(e.path())) dirs.push_back(e.path());
    }
    std::sort(dirs.begin(), dirs.end());
    for (const auto& d : dirs) {
      seq.references_.push_back(RgbdStream::open(d, d.filename().string(), true, n));
    }
  }

  if (const fs::path g = dir / "gt"; fs::exists(g)) {
    requireDirectory(g, "ground-truth folder");
    if (fs::exists(g / "joints.json")) {
      JointTrack track = readJointTrack(g / "joints.json", n);
      if (track.firstFrame != 0 || static_cast<int>(track.frames.size()) != n) {
        throw InputError(g / "joints.json",
                         "must cover the whole sequence: first_frame " +
                             std::to_string(track.firstFrame) + " and " +
                             std::to_string(track.frames.size()) + " entries for " +
                             std::to_string(n) + " frames");
      }
      seq.gt_.jointNames = std::move(track.names);
      seq.joints_ = std::move(track.frames);
      seq.gt_.joints = true;
    }
    if (fs::exists(g / "mesh")) {
      requireFrames(g / "mesh", n, "", "the sequence", /*directories=*/true);
      for (int i = 0; i < n; ++i) {
        for (const char* part : kGtMeshParts)
          requireFile(seq.gtMeshPath(i, part), "ground-truth mesh");
      }
      seq.gt_.meshes = true;
    }
    if (fs::exists(g / "labels")) {
      requireFrames(g / "labels", n, ".png", "the sequence");
      seq.gt_.labels = true;
    }
  }
  return seq;
}

double RgbdSequence::frameTime(int frame) const {
  main_.checkFrame(frame);
  return timestamps_.empty() ? frame / camera().fps : timestamps_[frame];
}

double RgbdSequence::frameInterval(int frame) const {
  if (frame == 0) {
    main_.checkFrame(frame);
    return 1.0 / camera().fps;
  }
  return frameTime(frame) - frameTime(frame - 1);
}

const RgbdStream& RgbdSequence::reference(const std::string& name) const {
  for (const auto& r : references_) {
    if (r.name() == name) return r;
  }
  throw InputError(dir() / rgbd_layout::referenceDir(name), "reference camera is missing");
}

fs::path RgbdSequence::gtMeshPath(int frame, const std::string& part) const {
  return dir() / rgbd_layout::gtMeshFile(frame, part);
}

fs::path RgbdSequence::gtLabelPath(int frame) const {
  return dir() / rgbd_layout::gtLabelFile(frame);
}

cv::Mat RgbdSequence::readGtLabels(int frame) const {
  main_.checkFrame(frame);
  if (!gt_.labels) throw std::logic_error("sequence has no ground-truth labels");
  const fs::path path = gtLabelPath(frame);
  cv::Mat labels = readLabelPng(path);
  const PinholeCamera& k = camera().intrinsics;
  if (labels.cols != k.width || labels.rows != k.height) {
    throw InputError(path, "labels are " + sizeText(labels) + " but the depth is " +
                               sizeText(k.width, k.height) + " (camera.json)");
  }
  double maxValue = 0;
  cv::Point where;
  cv::minMaxLoc(labels, nullptr, &maxValue, nullptr, &where);
  if (maxValue > kLabelSkin) {
    throw InputError(path, "label " + std::to_string(static_cast<int>(maxValue)) + " at pixel (" +
                               std::to_string(where.x) + ", " + std::to_string(where.y) +
                               ") is not one of 0 background, 1 upper, 2 lower, 3 skin");
  }
  return labels;
}

namespace {

/// @brief Accumulates DepthStats over frames.
class DepthAccumulator {
 public:
  void add(const cv::Mat& depth16, double depthScale, int frame) {
    cv::Mat valid = depth16 > 0;
    const int count = cv::countNonZero(valid);
    double lo = 0, hi = 0;
    cv::minMaxLoc(depth16, &lo, &hi, nullptr, nullptr, valid);
    min_ = std::min(min_, lo / depthScale);
    max_ = std::max(max_, hi / depthScale);
    valid_ += count;
    total_ += static_cast<long long>(depth16.total());
    const double fraction = static_cast<double>(count) / static_cast<double>(depth16.total());
    if (frame == 0 || fraction < worst_) {
      worst_ = fraction;
      worstFrame_ = frame;
    }
  }
  DepthStats stats() const {
    DepthStats s;
    s.minM = min_;
    s.maxM = max_;
    s.validFraction = total_ ? static_cast<double>(valid_) / static_cast<double>(total_) : 0.0;
    s.minFrameValidFraction = worst_;
    s.minFrameValidIndex = worstFrame_;
    return s;
  }

 private:
  double min_ = std::numeric_limits<double>::infinity();
  double max_ = 0;
  long long valid_ = 0;
  long long total_ = 0;
  double worst_ = 1;
  int worstFrame_ = 0;
};

}  // namespace

SequenceStats RgbdSequence::validateFull() const {
  DepthAccumulator mainAcc;
  std::vector<DepthAccumulator> refAcc(references_.size());
  SequenceStats stats;
  Progress progress("validate " + displayName(dir()), frameCount());
  for (int i = 0; i < frameCount(); ++i) {
    mainAcc.add(main_.readDepth(i), camera().depthScale, i);
    main_.readColor(i);
    for (std::size_t r = 0; r < references_.size(); ++r) {
      refAcc[r].add(references_[r].readDepth(i), references_[r].camera().depthScale, i);
      if (references_[r].hasColor()) references_[r].readColor(i);
    }
    if (gt_.labels) {
      const cv::Mat labels = readGtLabels(i);
      for (int v = 0; v < 4; ++v) stats.labelPixels[v] += cv::countNonZero(labels == v);
    }
    progress.tick();
  }
  stats.main = mainAcc.stats();
  for (const auto& a : refAcc) stats.references.push_back(a.stats());
  return stats;
}

// ---------------------------------------------------------------------------------------
// Summary and preview

std::vector<int> evenlySpacedFrames(int frames, int count) {
  std::vector<int> out;
  if (frames <= 0 || count <= 0) return out;
  if (count >= frames || frames == 1) {
    for (int i = 0; i < frames; ++i) out.push_back(i);
    return out;
  }
  if (count == 1) return {0};
  for (int k = 0; k < count; ++k) {
    const int i =
        static_cast<int>(std::lround(static_cast<double>(k) * (frames - 1) / (count - 1)));
    if (out.empty() || out.back() != i) out.push_back(i);
  }
  return out;
}

namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list args;
  va_start(args, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, args);
  va_end(args);
  return buf;
}

std::string intrinsicsText(const PinholeCamera& k) {
  return format("%dx%d, fx %g fy %g cx %g cy %g", k.width, k.height, k.fx, k.fy, k.cx, k.cy);
}

std::string depthText(const DepthStats& d) {
  return format("%.3f .. %.3f m over valid pixels, valid fraction %.3f (lowest %.3f in frame %s)",
                d.minM, d.maxM, d.validFraction, d.minFrameValidFraction,
                frameFileName(d.minFrameValidIndex, "").c_str());
}

std::string rangeText(const std::optional<FrameRange>& r) {
  if (!r) return "not given";
  return format("[%d, %d) (%d frame%s)", r->first, r->end, r->size(), r->size() == 1 ? "" : "s");
}

}  // namespace

std::string sequenceSummary(const RgbdSequence& seq, const SequenceStats& stats) {
  const CameraInfo& c = seq.camera();
  const int n = seq.frameCount();
  std::string s;
  s += "sequence: " + seq.dir().string() + "\n";
  s += format("frames: %d\n", n);
  s += format("resolution: %dx%d\n", c.intrinsics.width, c.intrinsics.height);
  s += format("intrinsics: fx %g fy %g cx %g cy %g\n", c.intrinsics.fx, c.intrinsics.fy,
              c.intrinsics.cx, c.intrinsics.cy);
  s += format("depth scale: %g units per metre\n", c.depthScale);
  s += format("fps: %g (camera.json)\n", c.fps);
  if (seq.hasTimestamps()) {
    std::vector<double> dt;
    for (int i = 1; i < n; ++i) dt.push_back(seq.frameInterval(i));
    std::sort(dt.begin(), dt.end());
    const double median = dt.empty() ? 1.0 / c.fps : dt[dt.size() / 2];
    s += format(
        "timestamps: %.6f .. %.6f s (%.3f s long), frame interval %.4f .. %.4f s, median %.4f s "
        "(%.2f Hz)\n",
        seq.timestamps().front(), seq.timestamps().back(),
        seq.timestamps().back() - seq.timestamps().front(), dt.empty() ? median : dt.front(),
        dt.empty() ? median : dt.back(), median, 1.0 / median);
  } else {
    s += "timestamps: none (constant frame rate from fps)\n";
  }
  s += "depth: " + depthText(stats.main) + "\n";
  s += "turnaround: " + rangeText(seq.turnaround()) + "\n";
  s += "performance: " + rangeText(seq.performance()) + "\n";
  s += format("reference cameras: %zu\n", seq.references().size());
  for (std::size_t r = 0; r < seq.references().size(); ++r) {
    const RgbdStream& ref = seq.references()[r];
    const Eigen::Vector3d centre = ref.camera().T_main_from_cam->topRightCorner<3, 1>();
    s += "  " + ref.name() + ": " + intrinsicsText(ref.camera().intrinsics) +
         format(", depth scale %g, colour %s, centre (%.3f, %.3f, %.3f) m in the main camera\n",
                ref.camera().depthScale, ref.hasColor() ? "yes" : "no", centre.x(), centre.y(),
                centre.z());
    if (r < stats.references.size()) s += "    depth: " + depthText(stats.references[r]) + "\n";
  }
  const GroundTruthInfo& gt = seq.groundTruth();
  if (!gt.any()) {
    s += "ground truth: none\n";
  } else {
    s += format("ground truth: joints %s, meshes %s, labels %s\n",
                gt.joints ? format("yes (24 x %d frames)", n).c_str() : "no",
                gt.meshes ? format("yes (%d frames x body/upper/lower)", n).c_str() : "no",
                gt.labels ? format("yes (%d frames)", n).c_str() : "no");
    if (gt.labels) {
      double total = 0;
      for (const long long v : stats.labelPixels) total += static_cast<double>(v);
      if (total > 0) {
        s += format("  label fractions: background %.3f, upper %.3f, lower %.3f, skin %.3f\n",
                    stats.labelPixels[0] / total, stats.labelPixels[1] / total,
                    stats.labelPixels[2] / total, stats.labelPixels[3] / total);
      }
    }
  }
  return s;
}

cv::Mat sequenceContactSheet(const RgbdSequence& seq, const std::vector<int>& frames,
                             const std::string& title) {
  const DepthColorRange range;
  std::vector<SheetCell> cells;
  int columns = 2;
  for (const int i : frames) {
    const std::string f = frameFileName(i, "");
    cells.push_back({seq.readColor(i), f + " colour"});
    cells.push_back(
        {colorizeDepthRaw(seq.readDepth(i), seq.camera().depthScale, range), f + " depth"});
    columns = 2;
    if (seq.groundTruth().labels) {
      cells.push_back({colorizeLabels(seq.readGtLabels(i)), f + " gt labels", true});
      ++columns;
    }
    for (const RgbdStream& ref : seq.references()) {
      cells.push_back({colorizeDepthRaw(ref.readDepth(i), ref.camera().depthScale, range),
                       f + " " + ref.name() + " depth"});
      ++columns;
    }
  }
  ContactSheetOptions options;
  options.columns = columns;
  options.title =
      format("%s  depth %.1f-%.1f m", (title.empty() ? displayName(seq.dir()) : title).c_str(),
             range.nearM, range.farM);
  return composeContactSheet(cells, options);
}

// ---------------------------------------------------------------------------------------
// Writer

RgbdSequenceWriter::RgbdSequenceWriter(FileSink sink, CameraInfo camera)
    : sink_(std::move(sink)), camera_(std::move(camera)) {
  if (const std::string p = camera_.intrinsics.problem(); !p.empty()) {
    throw std::invalid_argument("RgbdSequenceWriter: " + p);
  }
  if (camera_.T_main_from_cam) {
    throw std::invalid_argument("RgbdSequenceWriter: the main camera has no T_main_from_cam");
  }
  sink_.write(rgbd_layout::kCamera, [&](const fs::path& tmp) { writeCameraJson(tmp, camera_); });
}

bool RgbdSequenceWriter::hasFrame(int frame) const {
  return sink_.has(rgbd_layout::depthFile(frame)) && sink_.has(rgbd_layout::colorFile(frame));
}

void RgbdSequenceWriter::writeFrame(int frame, const cv::Mat& color, const cv::Mat& depth) {
  checkImage(color, CV_8UC3, camera_, "colour");
  checkImage(depth, CV_16UC1, camera_, "depth");
  sink_.write(rgbd_layout::colorFile(frame),
              [&](const fs::path& tmp) { imwriteOrThrow(tmp, color); });
  sink_.write(rgbd_layout::depthFile(frame),
              [&](const fs::path& tmp) { imwriteOrThrow(tmp, depth); });
}

void RgbdSequenceWriter::writeTimestamps(const std::vector<double>& seconds) {
  std::string text;
  for (const double t : seconds) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, t);
    text.append(buf, res.ptr);
    text += '\n';
  }
  sink_.write(rgbd_layout::kTimestamps, [&](const fs::path& tmp) { writeTextFile(tmp, text); });
}

void RgbdSequenceWriter::writeRanges(const std::optional<FrameRange>& turnaround,
                                     const std::optional<FrameRange>& performance) {
  OrderedJson j = OrderedJson::object();
  if (turnaround) j["turnaround"] = {turnaround->first, turnaround->end};
  if (performance) j["performance"] = {performance->first, performance->end};
  sink_.write(rgbd_layout::kSequence,
              [&](const fs::path& tmp) { writeTextFile(tmp, j.dump(2) + "\n"); });
}

void RgbdSequenceWriter::writeReferenceCamera(const std::string& name, const CameraInfo& camera) {
  if (!camera.T_main_from_cam) {
    throw std::invalid_argument("RgbdSequenceWriter: reference camera needs T_main_from_cam");
  }
  sink_.write(rgbd_layout::referenceDir(name) + "/" + rgbd_layout::kCamera,
              [&](const fs::path& tmp) { writeCameraJson(tmp, camera); });
  references_.emplace_back(name, camera);
}

void RgbdSequenceWriter::writeReferenceFrame(const std::string& name, int frame,
                                             const cv::Mat& depth, const cv::Mat& color) {
  const auto it = std::find_if(references_.begin(), references_.end(),
                               [&](const auto& r) { return r.first == name; });
  if (it == references_.end()) {
    throw std::invalid_argument("RgbdSequenceWriter: write the camera of reference " + name +
                                " first");
  }
  const std::string base = rgbd_layout::referenceDir(name) + "/";
  checkImage(depth, CV_16UC1, it->second, "reference depth");
  sink_.write(base + rgbd_layout::depthFile(frame),
              [&](const fs::path& tmp) { imwriteOrThrow(tmp, depth); });
  if (!color.empty()) {
    checkImage(color, CV_8UC3, it->second, "reference colour");
    sink_.write(base + rgbd_layout::colorFile(frame),
                [&](const fs::path& tmp) { imwriteOrThrow(tmp, color); });
  }
}

void RgbdSequenceWriter::writeGtLabels(int frame, const cv::Mat& labels) {
  checkImage(labels, CV_8UC1, camera_, "labels");
  sink_.write(rgbd_layout::gtLabelFile(frame),
              [&](const fs::path& tmp) { imwriteOrThrow(tmp, labels); });
}

void RgbdSequenceWriter::writeGtJoints(const std::vector<std::string>& names,
                                       const std::vector<std::array<Eigen::Vector3d, 24>>& frames) {
  if (names.size() != 24) throw std::invalid_argument("RgbdSequenceWriter: need 24 joint names");
  const std::string text = jointTrackText(JointTrack{names, 0, frames});
  sink_.write("gt/joints.json", [&](const fs::path& tmp) { writeTextFile(tmp, text); });
}

FrameRange selectFrameRange(const RgbdSequence& seq, const std::string& which) {
  if (which == "all") return {0, seq.frameCount()};
  if (which != "turnaround" && which != "performance") {
    throw UsageError("--frames must be turnaround, performance or all, got \"" + which + "\"");
  }
  const std::optional<FrameRange>& r = which == "turnaround" ? seq.turnaround() : seq.performance();
  if (!r || r->size() <= 0) {
    throw InputError(seq.dir() / "sequence.json", "names no " + which + " frames");
  }
  return *r;
}

}  // namespace simulcap
