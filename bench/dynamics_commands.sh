#!/usr/bin/env bash
# Whole-command timings of the dynamical models at the paper's scale (docs/PERFORMANCE.md):
# one hour of 25 fps frames, d = 32, 41 phones. A random DPDS (|a| < 0.95) is written as a model
# file, `lipmotion generate --sample` draws 1200 tracks of 3 s (GRID-like) from it, then
# `lipmotion train` fits every kind and `lipmotion generate` writes one hour of frames.
# Usage: bench/dynamics_commands.sh [BUILD_DIR] (default build); work files go to a temp folder.
set -euo pipefail
lipmotion="$(cd "${1:-build}" && pwd)/lipmotion"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
python3 - <<'PY'
import json, random
random.seed(1)
phones = "AA AE AH AO AW AY B CH D DH EH ER EY F G HH IH IY JH K L M N NG OW OY P R S SH T TH UH UW V W Y Z ZH SIL BR".split()
d = 32
model = {"format": "lipmotion-dynamics", "kind": "dpds", "version": 1, "dim": d, "fps": "25", "backoff": {},
         "output_noise": "shared", "transition": "diagonal",
         "output_variance": [random.uniform(0.01, 0.1) for _ in range(d)], "phones": {}}
for p in phones:
    model["phones"][p] = {"a": [random.uniform(-0.95, 0.95) for _ in range(d)],
                          "mu": [random.gauss(0, 1) for _ in range(d)],
                          "nu": [random.gauss(0, 1) for _ in range(d)],
                          "first_variance": [random.uniform(0.01, 0.1) for _ in range(d)]}
json.dump(model, open("truth.json", "w"))
def labels(seconds):
    # HTK .lab (100 ns units): silence, then phones of 2-8 frames (80-320 ms), then silence.
    lines, t = [], 0
    def add(phone, frames):
        nonlocal t
        lines.append(f"{t} {t + frames * 400000} {phone}"); t += frames * 400000
    add("SIL", random.randint(3, 10))
    while t < (seconds - 0.4) * 10**7:
        add(random.choice(phones[:39]), random.randint(2, 8))
    add("SIL", max(1, round((seconds * 10**7 - t) / 400000)))
    return "\n".join(lines) + "\n"
for i in range(1200):
    open(f"clip{i:04d}.lab", "w").write(labels(3.0))
open("hour.lab", "w").write(labels(3600.0))
PY
mkdir tracks
for i in $(seq -f %04g 0 1199); do
  "$lipmotion" generate --model truth.json --labels "clip$i.lab" --fps 25 --sample --seed "$((10#$i))" -o "tracks/clip$i.track.csv"
done
echo "tracks: $(ls tracks | wc -l) files, $(cat tracks/*.track.csv | grep -c '^[0-9]') frames"
for kind in dpds slds brand hmm arhmm; do
  /usr/bin/time -f "train $kind: %e s wall, %U s user, %M KiB" "$lipmotion" train --model "$kind" tracks -o "$kind.json"
done
/usr/bin/time -f "train dpds --full-transition: %e s wall, %U s user, %M KiB" "$lipmotion" train --model dpds --full-transition tracks -o dpds_full.json
/usr/bin/time -f "generate dpds, one hour: %e s wall, %M KiB" "$lipmotion" generate --model dpds.json --labels hour.lab --fps 25 -o hour.track.csv
echo "frames written: $(grep -c '^[0-9]' hour.track.csv)"
/usr/bin/time -f "generate brand, one hour: %e s wall, %M KiB" "$lipmotion" generate --model brand.json --labels hour.lab --fps 25 -o hour_brand.track.csv
awk '{ printf "%.7f %.7f %s\n", $1 / 1e7, $2 / 1e7, $3 }' hour.lab > hour.txt
/usr/bin/time -f "stream dpds, one hour: %e s wall, %M KiB" "$lipmotion" stream --model dpds.json --fps 25 < hour.txt > hour_stream.track.csv
cmp <(grep '^[0-9]' hour.track.csv) <(grep '^[0-9]' hour_stream.track.csv) && echo "stream rows = generate rows"
