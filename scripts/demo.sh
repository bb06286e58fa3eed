#!/usr/bin/env bash
# Installs what is missing, builds, and runs the main job on the embedded default input,
# then prints where the results are.
#
# Until the synthetic human generator exists (its issue replaces this input), the embedded
# default is the procedural test scene of datasets/testscene: three coloured spheres over a
# floor, rendered with the Kinect noise model. The demo generates it once (reused when
# present) and runs every existing stage on it through pipelines/simulcap.mk.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${SIMULCAP_BUILD_DIR:-build}
export SIMULCAP_BUILD_DIR=$BUILD_DIR
SEQ=${SIMULCAP_DEMO_SEQ:-sequences/testscene}
RUN=${SIMULCAP_DEMO_RUN:-runs/testscene}

scripts/setup.sh
cmake --build "$BUILD_DIR" -j "$(nproc)"
BIN=$BUILD_DIR/bin

if [ ! -f "$SEQ/stage.json" ]; then
  echo "demo: generating $SEQ" >&2
  "$BIN/simulcap-testscene" --output "$SEQ" --frames 90 --seed 1
fi

make --no-print-directory -f pipelines/simulcap.mk SEQ="$SEQ" RUN="$RUN" BIN="$BIN"

cat <<TXT

demo: done.
  input sequence     $SEQ/            (format: datasets/README.md)
  validation report  $RUN/inspect/summary.txt
  contact sheet      $RUN/inspect/sheet.png
TXT
