#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the embedded default input,
# then prints where the results are.
#
# The embedded default is the synthetic sequence of datasets/synth (simulcap-synth --preset
# default: a clothed person turning around once in A-pose, then performing; Kinect-like
# main camera and a reference camera behind, full ground truth). The demo generates it once
# (about 4 minutes on 2 cores; reused when present) and runs every existing stage on it
# through pipelines/simulcap.mk.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${SIMULCAP_BUILD_DIR:-build}
export SIMULCAP_BUILD_DIR=$BUILD_DIR
SEQ=${SIMULCAP_DEMO_SEQ:-sequences/synth-default}
RUN=${SIMULCAP_DEMO_RUN:-runs/synth-default}

scripts/setup.sh
cmake --build "$BUILD_DIR" -j "$(nproc)"
BIN=$BUILD_DIR/bin

# A sequence from an older generator (without gt/canonical/outer.ply, which fuse's
# evaluation needs) is generated again.
if [ -f "$SEQ/stage.json" ] && [ ! -f "$SEQ/gt/canonical/outer.ply" ]; then
  echo "demo: $SEQ comes from an older generator (no gt/canonical/outer.ply): generating it again" >&2
  rm -rf "$SEQ"
fi
if [ ! -f "$SEQ/stage.json" ]; then
  echo "demo: generating $SEQ" >&2
  "$BIN/simulcap-synth" --preset default --output "$SEQ" --seed 1
fi

make --no-print-directory -f pipelines/simulcap.mk SEQ="$SEQ" RUN="$RUN" BIN="$BIN" all capture \
  $([ -f "$SEQ/gt/joints.json" ] && echo evaluate)

cat <<TXT

demo: done.
  input sequence     $SEQ/            (format: datasets/README.md)
  validation report  $RUN/inspect/summary.txt
  contact sheet      $RUN/inspect/sheet.png
  generator's sheet  $SEQ/preview.png
  canonical avatar   $RUN/canonical/dressed.png (ground truth, first turn-around frame)
  garment labels     $RUN/parse/ (labels/, colors.json, prior.png, sheet.png)
  body tracking      $RUN/track-body/ (poses.json, joints.json, frames.csv, preview_*.png)
  canonical volumes  $RUN/fuse/ (tsdf.vdb, parsing.vdb, surface.ply, surface.png, slices.png)
  closed surface     $RUN/mesh/ (dressed.ply, dressed.png, report.json: checks, genus, timings)
  evaluations        $RUN/eval/parse/report.json (label IoU), $RUN/eval/track-body/report.json (MPJPE, front share, lost frames),
                     $RUN/eval/fuse/report.json (surface accuracy and completeness),
                     $RUN/eval/mesh/report.json (closed surface accuracy, leg separation)
TXT
