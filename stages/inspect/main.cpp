// simulcap-inspect: validates an RGBD sequence folder, prints a summary and optionally
// writes a contact sheet PNG. Writes nothing into the sequence.

#include <algorithm>
#include <iostream>

#include "base/Error.h"
#include "base/Files.h"
#include "io/PngIO.h"
#include "io/RgbdSequence.h"
#include "stage/Stage.h"

using namespace simulcap;

namespace {

/// @brief Rejects a sheet path that could not be written or would land in the input.
void checkSheetPath(const fs::path& sheet, const fs::path& sequence) {
  if (fs::is_directory(sheet)) throw InputError(sheet, "--sheet path is a directory, not a file");
  if (sheet.extension() != ".png")
    throw UsageError("--sheet must name a .png file: " + sheet.string());
  const fs::path s = fs::weakly_canonical(fs::absolute(sheet));
  const fs::path q = fs::weakly_canonical(fs::absolute(sequence));
  const auto [qEnd, sIt] = std::mismatch(q.begin(), q.end(), s.begin(), s.end());
  if (qEnd == q.end()) {
    throw InputError(sheet, "is inside the input sequence " + sequence.string() +
                                "; outputs never go into inputs");
  }
}

}  // namespace

int main(int argc, char** argv) {
  CommandSpec spec;
  spec.name = "inspect";
  spec.summary = "validate an RGBD sequence folder and summarise it";
  spec.description =
      "Reads every file of SEQ_DIR (the layout of datasets/README.md: camera.json, color/, "
      "depth/, optional timestamps.txt, sequence.json, reference/, gt/), checks it and prints "
      "a summary on stdout. The first problem is reported with its file and exit code 2. "
      "With --sheet, also writes a contact sheet PNG (colour, colourised depth, ground-truth "
      "labels and reference depth of evenly spaced frames); it must lie outside SEQ_DIR.";
  spec.writesOutput = false;
  spec.positional("SEQ_DIR", "the sequence folder");
  spec.option("sheet", "FILE.png", "write a contact sheet here (outside SEQ_DIR)");
  spec.option("frames", "N", "frames on the contact sheet, evenly spaced", "6");

  return runStage(argc, argv, spec, [](StageContext& ctx) {
    const fs::path dir = ctx.args().positional(0);
    const bool sheet = ctx.args().given("sheet");
    const int sheetFrames = ctx.args().intValue("frames");
    if (sheetFrames < 1) throw UsageError("--frames must be at least 1");
    if (sheet) checkSheetPath(ctx.args().value("sheet"), dir);

    const RgbdSequence seq = RgbdSequence::open(dir);
    const SequenceStats stats = seq.validateFull();
    std::cout << sequenceSummary(seq, stats) << std::flush;

    if (sheet) {
      const fs::path path = ctx.args().value("sheet");
      const cv::Mat image =
          sequenceContactSheet(seq, evenlySpacedFrames(seq.frameCount(), sheetFrames));
      if (!path.parent_path().empty()) fs::create_directories(path.parent_path());
      writePng(path, image);
      std::cout << "contact sheet: " << path.string() << "\n";
    }
  });
}
