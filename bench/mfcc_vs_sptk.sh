#!/usr/bin/env bash
# Whole-command comparison of `lipmotion mfcc` with SPTK's pipeline (docs/FORMATS.md, "MFCC features") on the same five
# minutes of GRID audio: the first 100 'train' clips of data/grid_s1/SPLIT.tsv, from
# ../shared/data/grid_s1, decoded to 16 kHz mono once (ffmpeg) and concatenated. SPTK reads the
# raw 16-bit samples, lipmotion the same samples as a wav file. Needs hyperfine and sptk.
# Usage: [GRID_CORPUS=DIR] bench/mfcc_vs_sptk.sh [WORKDIR]   (from the repository root, after scripts/build)
set -euo pipefail
corpus=${GRID_CORPUS:-../shared/data/grid_s1}/video
work=${1:-build/bench/mfcc_vs_sptk}
lipmotion=$PWD/build/lipmotion
sptk=/usr/libexec/sptk/bin
mkdir -p "$work/clips"

if [ ! -f "$work/all16k.wav" ]; then
  : > "$work/all16k.raw"
  for id in $(awk '$2 == "train" {print $1}' data/grid_s1/SPLIT.tsv | head -100); do
    ffmpeg -nostdin -loglevel error -y -i "$corpus/$id.mpg" -ac 1 -ar 16000 -f s16le "$work/clips/$id.raw"
    ffmpeg -nostdin -loglevel error -y -f s16le -ar 16000 -ac 1 -i "$work/clips/$id.raw" "$work/clips/$id.wav"
    cat "$work/clips/$id.raw" >> "$work/all16k.raw"
    rm "$work/clips/$id.raw"
  done
  ffmpeg -nostdin -loglevel error -y -f s16le -ar 16000 -ac 1 -i "$work/all16k.raw" "$work/all16k.wav"
fi
samples=$(( $(stat -c %s "$work/all16k.raw") / 2 ))
echo "audio: $samples samples = $(( samples / 16000 )) s at 16 kHz" >&2

cd "$work"
hyperfine --warmup 2 --min-runs 10 --export-markdown results.md \
  -n "SPTK x2x | frame | mfcc" \
  "$sptk/x2x +sf all16k.raw | $sptk/frame -l 400 -p 160 -n | $sptk/mfcc -l 400 -L 512 -m 12 -n 26 -s 16 -a 0.97 -c 22 -w 0 -0 > sptk.mfcc" \
  -n "lipmotion mfcc (2 threads)" \
  "$lipmotion mfcc all16k.wav -o lipmotion.mfc" \
  -n "lipmotion mfcc (1 thread)" \
  "LIPMOTION_THREADS=1 $lipmotion mfcc all16k.wav -o lipmotion.mfc" \
  -n "lipmotion mfcc, 100 clips" \
  "$lipmotion mfcc clips/*.wav -o per_clip"
