#!/usr/bin/env bash
# Compares OpenCV contrib's FacemarkAAM with lipmotion's AAM on held-out GRID clips, as the issue
# describes it: FacemarkAAM trained on 100 dlib-annotated 'train' frames, tracking from dlib's
# first-frame points; both measured against dlib's per-frame predictions on the same test clips.
# Needs libopencv-contrib-dev (not a lipmotion dependency: apt-get install libopencv-contrib-dev)
# and a built lipmotion. Usage: bench/facemark_aam_compare.sh [GRID_S1_DIR] [TEST_ID…]
set -euo pipefail
cd "$(dirname "$0")/.."
corpus="${1:-../shared/data/grid_s1}"
shift || true
tests=("$@")
[ ${#tests[@]} -gt 0 ] || tests=(bbie9s bbir7s bbwg2p)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

# libopencv-contrib-dev alone ships no opencv4.pc (libopencv-dev does): name the parts used.
opencv_flags=(-I/usr/include/opencv4 -lopencv_face -lopencv_objdetect -lopencv_photo -lopencv_imgcodecs -lopencv_imgproc -lopencv_core)
g++ -O2 -std=c++17 bench/facemark_aam_compare.cpp -o "$work/facemark_aam_compare" "${opencv_flags[@]}"

# 100 frames from the first 40 'train' clips (enough variety for 100 frames, and quick).
train=()
while IFS=$'\t' read -r id role _; do
  [ "$role" = "train" ] && [ ${#train[@]} -lt 40 ] && train+=("$corpus/video/$id.mpg")
done < <(grep -v '^#' data/grid_s1/SPLIT.tsv)
build/lipmotion aam annotate "${train[@]}" -o "$work/train" --frames 100 >/dev/null

test_dirs=()
for id in "${tests[@]}"; do
  # dlib on every frame of the clip: all 75 frames become the reference.
  build/lipmotion aam annotate "data/grid_s1/video/$id.mpg" -o "$work/test/$id" --frames 75 --detect-every 1 >/dev/null
  test_dirs+=("$work/test/$id")
done
"$work/facemark_aam_compare" "$work/train" "${test_dirs[@]}"
videos=()
for id in "${tests[@]}"; do videos+=("data/grid_s1/video/$id.mpg"); done
build/lipmotion aam evaluate "${videos[@]}" --aam models/grid_s1/face.aam | tail -1 |
  awk '{printf "lipmotion AAM: error %s%% of eye distance, jitter %s%% (dlib %s%%), %s frames/s (decoding included)\n", $4, $5, $6, $8}'
