#!/usr/bin/env python3
"""How generated face tracks compare with real ones, pooled over clips, by the measures of a
speaker's report card (src/speaker/build.hpp, HeldOutFigures): the L1 error, the real tracks' own
spread (mean absolute deviation from their mean face), the L1 relative to it, and the velocity ratio.

    scripts/compare_tracks.py REAL_DIR GENERATED_DIR    (ID.track.csv in both; IDs in both are used)
"""
import glob
import math
import os
import sys


def features(path):
    with open(path) as f:
        return [[float(x) for x in line.rstrip("\n").split(",")[3:]] for line in f
                if not line.startswith("#") and not line.startswith("frame")]


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    real, generated = [], []
    for path in sorted(glob.glob(os.path.join(sys.argv[1], "*.track.csv"))):
        other = os.path.join(sys.argv[2], os.path.basename(path))
        if os.path.exists(other):
            real.append(features(path))
            generated.append(features(other))
    if not real:
        sys.exit("compare_tracks: no track is in both folders")
    d = len(real[0][0])
    n = sum(len(track) for track in real)
    mean = [sum(frame[k] for track in real for frame in track) / n for k in range(d)]
    l1 = sum(abs(x - y) for a, b in zip(generated, real) for fa, fb in zip(a, b) for x, y in zip(fa, fb)) / (n * d)
    spread = sum(abs(frame[k] - mean[k]) for track in real for frame in track for k in range(d)) / (n * d)

    def motion(tracks):
        return sum((t[i][k] - t[i - 1][k]) ** 2 for t in tracks for i in range(1, len(t)) for k in range(d))

    print(f"{len(real)} clips: L1 {l1:.3f}, spread {spread:.3f}, relative L1 {l1 / spread:.3f}, "
          f"velocity ratio {math.sqrt(motion(generated) / motion(real)):.3f}")


if __name__ == "__main__":
    main()
