#pragma once
/// @file RgbdSequence.h
/// @brief The project's RGBD sequence folder (datasets/README.md has the full format):
///
///   camera.json                    intrinsics, depth_scale (units per metre), fps
///   color/000000.png ...           8-bit RGB, registered to the depth
///   depth/000000.png ...           16-bit, 0 = no measurement
///   timestamps.txt                 optional: one time in seconds per frame
///   sequence.json                  optional: {"turnaround": [a, b), "performance": [c, d)}
///   reference/<name>/              optional second cameras (evaluation only)
///   gt/                            optional ground truth (joints, meshes, labels)
///
/// Camera frames are OpenCV's (x right, y down, z forward), lengths in metres. Every
/// problem is reported as an InputError naming the exact file.

#include <array>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core/mat.hpp>

#include "base/FileSink.h"
#include "camera/PinholeCamera.h"

namespace simulcap {

namespace fs = std::filesystem;

/// @brief One camera of a sequence: intrinsics plus how to read its depth.
struct CameraInfo {
  PinholeCamera intrinsics;
  double depthScale = 1000.0;  ///< depth PNG units per metre (1000 = millimetres)
  double fps = 30.0;           ///< nominal frame rate
  /// Reference cameras only: maps this camera's coordinates to the main camera's.
  std::optional<Eigen::Matrix4d> T_main_from_cam;
};

/// @brief Reads and validates a camera.json. @p reference: a reference camera, which must
/// carry "T_main_from_cam" (a rigid transform); the main camera must not.
CameraInfo readCameraJson(const fs::path& file, bool reference = false);

/// @brief Writes @p camera as camera.json (not atomic: use inside an atomic writer).
void writeCameraJson(const fs::path& file, const CameraInfo& camera);

/// @brief Half-open frame range [first, end).
struct FrameRange {
  int first = 0;
  int end = 0;
  int size() const { return end - first; }
  bool contains(int i) const { return i >= first && i < end; }
};

/// @brief The relative paths of the layout (shared by reader, writer and tools).
namespace rgbd_layout {
inline constexpr const char* kCamera = "camera.json";
inline constexpr const char* kTimestamps = "timestamps.txt";
inline constexpr const char* kSequence = "sequence.json";
std::string depthFile(int frame);                            ///< "depth/000012.png"
std::string colorFile(int frame);                            ///< "color/000012.png"
std::string referenceDir(const std::string& name);           ///< "reference/<name>"
std::string gtLabelFile(int frame);                          ///< "gt/labels/000012.png"
std::string gtMeshFile(int frame, const std::string& part);  ///< "gt/mesh/000012/body.ply"
}  // namespace rgbd_layout

/// @brief Ground-truth mesh parts stored per frame under gt/mesh/%06d/.
inline const std::array<const char*, 3> kGtMeshParts = {"body", "upper", "lower"};

/// @brief Ground-truth label values in gt/labels/*.png.
enum GtLabel : unsigned char {
  kLabelBackground = 0,
  kLabelUpper = 1,
  kLabelLower = 2,
  kLabelSkin = 3
};

/// @brief A camera's frames inside a sequence: the main camera or one reference camera.
class RgbdStream {
 public:
  const std::string& name() const { return name_; }  ///< "main" or the reference name
  const fs::path& dir() const { return dir_; }
  const CameraInfo& camera() const { return camera_; }
  int frameCount() const { return frames_; }
  bool hasColor() const { return hasColor_; }

  fs::path depthPath(int frame) const;
  fs::path colorPath(int frame) const;

  /// @brief Raw depth (CV_16UC1), size checked against camera.json; a frame without any
  /// valid pixel is an error.
  cv::Mat readDepth(int frame) const;
  /// @brief Depth in metres (CV_32FC1), 0 = no measurement.
  cv::Mat readDepthMetres(int frame) const;
  /// @brief Colour (CV_8UC3, BGR in memory), size checked against the depth.
  cv::Mat readColor(int frame) const;

 private:
  friend class RgbdSequence;
  /// @brief Reads camera.json and counts depth/ (and color/) frames; @p expectedFrames < 0
  /// accepts any count.
  static RgbdStream open(const fs::path& dir, std::string name, bool reference, int expectedFrames);
  void checkFrame(int frame) const;
  std::string name_;
  fs::path dir_;
  CameraInfo camera_;
  int frames_ = 0;
  bool hasColor_ = false;
};

/// @brief Depth statistics of one camera over all frames.
struct DepthStats {
  double minM = 0;                   ///< smallest valid depth, metres
  double maxM = 0;                   ///< largest valid depth, metres
  double validFraction = 0;          ///< valid pixels / all pixels
  double minFrameValidFraction = 0;  ///< of the worst frame
  int minFrameValidIndex = 0;
};

/// @brief What validateFull() measured.
struct SequenceStats {
  DepthStats main;
  std::vector<DepthStats> references;      ///< in references() order
  std::array<long long, 4> labelPixels{};  ///< gt label histogram (when labels exist)
};

/// @brief Which ground truth a sequence holds (all present kinds are complete).
struct GroundTruthInfo {
  bool joints = false;
  bool meshes = false;  ///< gt/mesh/%06d/{body,upper,lower}.ply for every frame
  bool labels = false;  ///< gt/labels/%06d.png for every frame
  std::vector<std::string> jointNames;
  bool any() const { return joints || meshes || labels; }
};

/// @brief An opened, structurally validated RGBD sequence folder.
class RgbdSequence {
 public:
  /// @brief Opens @p dir and validates its structure: camera.json, contiguous frame
  /// numbering of depth/ and color/ (a gap is an error naming the missing file),
  /// timestamps.txt, sequence.json, reference cameras and gt/ presence. Images are not
  /// decoded here (see validateFull()).
  static RgbdSequence open(const fs::path& dir);

  const fs::path& dir() const { return main_.dir(); }
  int frameCount() const { return main_.frameCount(); }
  const CameraInfo& camera() const { return main_.camera(); }
  const RgbdStream& main() const { return main_; }

  cv::Mat readDepth(int frame) const { return main_.readDepth(frame); }
  cv::Mat readDepthMetres(int frame) const { return main_.readDepthMetres(frame); }
  cv::Mat readColor(int frame) const { return main_.readColor(frame); }

  /// @brief True if timestamps.txt exists.
  bool hasTimestamps() const { return !timestamps_.empty(); }
  const std::vector<double>& timestamps() const { return timestamps_; }
  /// @brief Time of @p frame in seconds: timestamps.txt, else frame / fps.
  double frameTime(int frame) const;
  /// @brief Seconds from frame - 1 to @p frame (timestamps.txt, else 1 / fps). Frame 0 has
  /// no predecessor and returns the nominal 1 / fps.
  double frameInterval(int frame) const;

  const std::optional<FrameRange>& turnaround() const { return turnaround_; }
  const std::optional<FrameRange>& performance() const { return performance_; }

  /// @brief Reference cameras (reference/<name>/), sorted by name.
  const std::vector<RgbdStream>& references() const { return references_; }
  /// @brief The reference camera called @p name; InputError if there is none.
  const RgbdStream& reference(const std::string& name) const;

  const GroundTruthInfo& groundTruth() const { return gt_; }
  /// @brief Joint positions per frame (main-camera coordinates, metres); empty without
  /// gt/joints.json. Joint order follows groundTruth().jointNames.
  const std::vector<std::array<Eigen::Vector3d, 24>>& gtJoints() const { return joints_; }
  /// @brief gt/mesh/%06d/<part>.ply (part: "body", "upper" or "lower").
  fs::path gtMeshPath(int frame, const std::string& part) const;
  fs::path gtLabelPath(int frame) const;
  /// @brief Ground-truth labels (CV_8UC1, values 0..3, size of the depth).
  cv::Mat readGtLabels(int frame) const;

  /// @brief Decodes every image of the sequence (main, references, gt labels) and checks
  /// it; throws the first problem found. Shows progress on stderr.
  SequenceStats validateFull() const;

 private:
  RgbdStream main_;
  std::vector<double> timestamps_;
  std::optional<FrameRange> turnaround_;
  std::optional<FrameRange> performance_;
  std::vector<RgbdStream> references_;
  GroundTruthInfo gt_;
  std::vector<std::array<Eigen::Vector3d, 24>> joints_;
};

/// @brief The frames a stage's --frames names: "turnaround" or "performance" (the ranges of
/// sequence.json; InputError naming it when the sequence has none) or "all"; UsageError for
/// another word.
FrameRange selectFrameRange(const RgbdSequence& seq, const std::string& which);

/// @brief @p count frame numbers spread evenly over [0, frames), first and last included
/// (all frames when count >= frames).
std::vector<int> evenlySpacedFrames(int frames, int count);

/// @brief The human-readable summary that simulcap-inspect prints: frames, resolution,
/// intrinsics, timing, depth range and valid fraction, ranges, references, ground truth.
std::string sequenceSummary(const RgbdSequence& seq, const SequenceStats& stats);

/// @brief Contact sheet of @p frames: one row per frame with colour, colourised depth
/// (fixed range of image/Colorize.h), ground-truth labels and each reference depth.
/// @p title heads the sheet (default: the folder's name; stages writing into a partial
/// folder pass a name that does not depend on where the output goes).
cv::Mat sequenceContactSheet(const RgbdSequence& seq, const std::vector<int>& frames,
                             const std::string& title = "");

/// @brief Writes a sequence in the layout above (used by converters and the generator).
class RgbdSequenceWriter {
 public:
  /// @brief Writes camera.json at once.
  RgbdSequenceWriter(FileSink sink, CameraInfo camera);

  const CameraInfo& camera() const { return camera_; }
  /// @brief True if both files of @p frame are already written.
  bool hasFrame(int frame) const;
  /// @brief Writes color (CV_8UC3 BGR) and depth (CV_16UC1) of @p frame, both of the
  /// camera's size (std::invalid_argument otherwise).
  void writeFrame(int frame, const cv::Mat& color, const cv::Mat& depth);
  /// @brief timestamps.txt (shortest round-trip decimal form, one per line).
  void writeTimestamps(const std::vector<double>& seconds);
  /// @brief sequence.json; either range may be absent.
  void writeRanges(const std::optional<FrameRange>& turnaround,
                   const std::optional<FrameRange>& performance);
  /// @brief reference/<name>/camera.json (@p camera must have T_main_from_cam).
  void writeReferenceCamera(const std::string& name, const CameraInfo& camera);
  /// @brief reference/<name>/depth (and color, unless @p color is empty) of @p frame.
  void writeReferenceFrame(const std::string& name, int frame, const cv::Mat& depth,
                           const cv::Mat& color = cv::Mat());
  /// @brief gt/labels/%06d.png (CV_8UC1, values 0..3, the camera's size).
  void writeGtLabels(int frame, const cv::Mat& labels);
  /// @brief gt/joints.json: 24 names and one row of 24 positions per frame.
  void writeGtJoints(const std::vector<std::string>& names,
                     const std::vector<std::array<Eigen::Vector3d, 24>>& frames);
  /// @brief The sink, for files this class does not format (gt meshes: write PLY to
  /// rgbd_layout::gtMeshFile(frame, part)).
  const FileSink& sink() const { return sink_; }

 private:
  FileSink sink_;
  CameraInfo camera_;
  std::vector<std::pair<std::string, CameraInfo>> references_;
};

}  // namespace simulcap
