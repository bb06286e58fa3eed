#pragma once
/// @file TumImport.h
/// @brief Reading TUM RGB-D benchmark folders (rgb.txt, depth.txt, rgb/, depth/; depth
/// 16-bit with 5000 units per metre) and converting them into an RgbdSequence folder.
///
/// Frames are paired like TUM's associate.py: every (rgb, depth) pair whose timestamps
/// differ by less than a maximum is a candidate, candidates are taken in order of
/// increasing difference, and each image is used at most once.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "io/RgbdSequence.h"

namespace simulcap {

/// @brief One line "timestamp filename" of rgb.txt / depth.txt.
struct TumEntry {
  double time = 0;
  std::string file;  ///< relative to the TUM folder
};

/// @brief One associated colour/depth pair.
struct TumFrame {
  double rgbTime = 0;
  std::string rgbFile;
  double depthTime = 0;
  std::string depthFile;
};

/// @brief Depth units per metre of the TUM RGB-D benchmark.
inline constexpr double kTumDepthScale = 5000.0;
/// @brief associate.py's default maximum time difference, seconds.
inline constexpr double kTumMaxDt = 0.02;

/// @brief Intrinsics of a TUM preset: "ros" (ROS default 525/525/319.5/239.5, TUM's advice
/// for the pre-registered depth), "fr1", "fr2", "fr3" (TUM's published colour camera
/// calibrations; fr1/fr2 lens distortion is not modelled). std::nullopt for another name.
std::optional<PinholeCamera> tumPreset(const std::string& name);

/// @brief Reads rgb.txt or depth.txt ("timestamp filename" lines, '#' comments), sorted
/// by time. InputError naming the file and line on a malformed line.
std::vector<TumEntry> readTumList(const std::filesystem::path& file);

/// @brief Reads an associations file ("t_rgb rgb/x.png t_depth depth/y.png" per line; the
/// rgb and depth columns may be swapped, recognised by the folder names).
std::vector<TumFrame> readTumAssociations(const std::filesystem::path& file);

/// @brief Associates colour and depth by nearest timestamp (see the file comment); the
/// result is sorted by depth time.
std::vector<TumFrame> associateTum(const std::vector<TumEntry>& rgb,
                                   const std::vector<TumEntry>& depth, double maxDt);

/// @brief An opened TUM folder: the frame pairs and where they came from.
struct TumFolder {
  std::filesystem::path dir;
  std::vector<TumFrame> frames;  ///< strictly increasing depth times
  std::string source;            ///< "associations.txt" or "rgb.txt + depth.txt"
  int unmatchedDepth = 0;        ///< depth images left without a colour partner
  int unmatchedRgb = 0;
};

/// @brief Opens @p dir: @p associations if given, else associations.txt or associate.txt
/// when present, else rgb.txt + depth.txt associated with @p maxDt. Checks that every
/// listed image exists (images are decoded later).
TumFolder openTumFolder(const std::filesystem::path& dir, double maxDt = kTumMaxDt,
                        const std::filesystem::path& associations = {});

/// @brief Frame rate from the median interval between depth frames (30 if fewer than two).
double tumFrameRate(const TumFolder& tum);

/// @brief Writes @p tum through @p writer (whose camera's size must be the images' size):
/// depth values copied unchanged, colour re-encoded, then timestamps.txt from the depth
/// times. Frames the writer already has are skipped (resuming). Returns frames written.
int importTum(const TumFolder& tum, RgbdSequenceWriter& writer);

/// @brief Size of the first depth image (to fill in the camera before writing).
cv::Size tumImageSize(const TumFolder& tum);

}  // namespace simulcap
