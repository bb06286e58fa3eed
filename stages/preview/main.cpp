// simulcap-preview: a PNG picture of any artifact the pipeline reads or writes: meshes
// (.ply, .glb: shaded turntable views), float images (.exr: colourised depth or normal
// maps), PNG depth or label maps, and volumes (.vdb: slices through each float grid).

#include <opencv2/imgproc.hpp>

#include "base/Error.h"
#include "base/Files.h"
#include "image/Colorize.h"
#include "image/ContactSheet.h"
#include "io/ExrIO.h"
#include "io/GlbIO.h"
#include "io/PlyIO.h"
#include "io/PngIO.h"
#include "render/MeshPreview.h"
#include "stage/Stage.h"
#include "volume/VdbIO.h"
#include "volume/VolumePreview.h"

using namespace simulcap;

namespace {

cv::Mat previewMeshes(const std::vector<TriMesh>& meshes, int views) {
  std::vector<const TriMesh*> ptrs;
  for (const TriMesh& m : meshes) ptrs.push_back(&m);
  MeshPreviewOptions options;
  options.views = views;
  return renderMeshPreview(ptrs, options);
}

/// @brief 1 channel: depth in metres; 3 channels: a vector field in [-1, 1] (normals).
cv::Mat previewExr(const cv::Mat& image) {
  if (image.channels() == 1) return colorizeDepth(image);
  cv::Mat bgr;
  image.convertTo(bgr, CV_8UC3, 127.5, 127.5);
  if (bgr.channels() == 4) cv::cvtColor(bgr, bgr, cv::COLOR_BGRA2BGR);
  return bgr;
}

cv::Mat previewPng(const fs::path& file, double depthScale) {
  try {
    return colorizeDepthRaw(readDepthPng(file), depthScale);
  } catch (const InputError&) {
  }
  try {
    const cv::Mat labels = readLabelPng(file);
    double hi = 0;
    cv::minMaxLoc(labels, nullptr, &hi);
    return hi <= 3 ? colorizeLabels(labels) : readColorPng(file);
  } catch (const InputError&) {
  }
  return readColorPng(file);  // reports the problem if this is not an 8-bit PNG either
}

cv::Mat previewVdb(const fs::path& file) {
  const VdbGrids vdb = readVdb(file);
  std::vector<SheetCell> cells;
  for (const auto& [name, grid] : vdb.grids) {
    cv::Mat slices = renderVolumeSlices(*grid);
    if (!slices.empty()) cells.push_back({slices, name + " (x, y, z slices)", true});
  }
  if (cells.empty()) throw InputError(file, "holds no float grid to preview");
  ContactSheetOptions options;
  options.columns = 1;
  options.thumbWidth = 960;
  options.thumbHeight = 320;
  options.title = file.filename().string();
  return composeContactSheet(cells, options);
}

}  // namespace

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "preview";
  spec.summary = "write a PNG picture of an artifact (.ply .glb .exr .png .vdb)";
  spec.description =
      "Meshes are rendered shaded from --views directions around their vertical axis (view 0 "
      "is the capture camera's direction), depth in the fixed colormap of the contact sheets "
      "(0.3-4.0 m), 3-channel EXR as a normal map, label PNGs in the label colours, float VDB "
      "grids as three slices through the centre of their active voxels.";
  spec.writesOutput = false;
  spec.positional("FILE", "the artifact to show");
  spec.requiredOption("png", "OUT.png", "where to write the picture (atomically)");
  spec.option("views", "N", "views around a mesh", "3");
  spec.option("depth-scale", "UNITS", "16-bit depth PNG units per metre", "1000");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    const fs::path file = ctx.args().positional(0);
    const fs::path png = ctx.args().value("png");
    if (png.extension() != ".png") throw UsageError("--png must name a .png file");
    if (fs::is_directory(png)) throw InputError(png, "is a directory, not a PNG file path");
    if (fs::exists(file) && fs::exists(png) && fs::equivalent(file, png)) {
      throw InputError(png, "is the input itself; outputs never overwrite inputs");
    }
    requireFile(file, "artifact");
    const int views = ctx.args().intValue("views");
    if (views < 1 || views > 12) throw UsageError("--views must be 1..12");
    const double depthScale = ctx.args().doubleValue("depth-scale");
    if (!(depthScale > 0)) throw UsageError("--depth-scale must be positive");

    const std::string ext = file.extension().string();
    cv::Mat image;
    if (ext == ".ply") {
      image = previewMeshes({readPly(file)}, views);
    } else if (ext == ".glb") {
      std::vector<TriMesh> meshes;
      for (auto& m : readGlbMeshes(file)) meshes.push_back(std::move(m.mesh));
      image = previewMeshes(meshes, views);
    } else if (ext == ".exr") {
      image = previewExr(readExr(file));
    } else if (ext == ".png") {
      image = previewPng(file, depthScale);
    } else if (ext == ".vdb") {
      image = previewVdb(file);
    } else {
      throw InputError(file, "unknown artifact type \"" + ext + "\" (.ply .glb .exr .png .vdb)");
    }
    if (!png.parent_path().empty()) fs::create_directories(png.parent_path());
    writePng(png, image);
  });
}
