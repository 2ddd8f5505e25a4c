#!/usr/bin/env python3
"""Synthetic face tracks on GRID phone timings, for `lipmotion evaluate` without real face tracks.

Reads GRID word alignments (*.align, times in 1/25000 s), spreads each word's CMUdict phones
(first pronunciation, from `lipmotion phones`) evenly over the word, labels 25 fps frames by
voting (the phone covering most of each frame), and adds d features from a process that none of
the models is: per feature k, a second-order
articulator pulled towards the current phone's target, with process and observation noise,
        v_t = rho v_{t-1} + kappa_phone (target_phone,k - z_{t-1}) + w_t,   z_t = z_{t-1} + v_t,
        y_t = z_t + e_t,
with feature scales falling like a PCA spectrum (s_k = 1 / (1 + 0.3 k)).

    bench/eval_synthetic_tracks.py ALIGN_DIR OUT_DIR [--dim 32] [--seed 2007] [--lipmotion build/lipmotion]
"""
import argparse
import os
import random
import subprocess

FPS = 25
GRID_TICKS = 25000.0  # .align time units per second


def read_align(path):
    words = []
    with open(path) as f:
        for line in f:
            fields = line.split()
            if len(fields) == 3:
                words.append((int(fields[0]) / GRID_TICKS, int(fields[1]) / GRID_TICKS, fields[2]))
    return words


def pronunciations(lipmotion, words):
    out = subprocess.run([lipmotion, "phones", " ".join(sorted(words))], check=True, capture_output=True, text=True)
    first = {}
    for line in out.stdout.splitlines():
        word, phones = line.split("\t")
        first.setdefault(word.lower(), phones.split())
    return first


def frame_phones(words, lexicon):
    intervals = []
    for start, end, word in words:
        if word in ("sil", "sp"):
            intervals.append((start, end, "SIL"))
            continue
        phones = lexicon[word.lower()]
        step = (end - start) / len(phones)
        intervals += [(start + i * step, start + (i + 1) * step, p) for i, p in enumerate(phones)]
    duration = intervals[-1][1]
    frames = []
    t = 0
    while t / FPS < duration:
        lo, hi = t / FPS, (t + 1) / FPS
        best = max(intervals, key=lambda iv: min(hi, iv[1]) - max(lo, iv[0]))
        frames.append(best[2])
        t += 1
    return frames


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("align")
    parser.add_argument("out")
    parser.add_argument("--dim", type=int, default=32)
    parser.add_argument("--seed", type=int, default=2007)
    parser.add_argument("--lipmotion", default="build/lipmotion")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    d = args.dim
    scale = [1.0 / (1.0 + 0.3 * k) for k in range(d)]
    targets, speeds = {}, {}
    rho, noise = 0.5, 0.05

    def phone_parameters(phone):
        if phone not in targets:
            rest = phone in ("SIL", "BR")
            targets[phone] = [0.0 if rest else rng.gauss(0.0, s) for s in scale]
            speeds[phone] = rng.uniform(0.15, 0.4)
        return targets[phone], speeds[phone]

    os.makedirs(args.out, exist_ok=True)
    aligns = sorted(n for n in os.listdir(args.align) if n.endswith(".align"))
    sentences = {n: read_align(os.path.join(args.align, n)) for n in aligns}
    vocabulary = {w for words in sentences.values() for _, _, w in words if w not in ("sil", "sp")}
    lexicon = pronunciations(args.lipmotion, vocabulary)
    for name in aligns:
        phones = frame_phones(sentences[name], lexicon)
        z = [0.0] * d
        v = [0.0] * d
        out = [f"# fps={FPS}", f"# source=synthetic from {name}",
               "frame,t,phone," + ",".join(f"y{k}" for k in range(d))]
        for frame, phone in enumerate(phones):
            target, kappa = phone_parameters(phone)
            for k in range(d):
                v[k] = rho * v[k] + kappa * (target[k] - z[k]) + rng.gauss(0.0, noise * scale[k])
                z[k] += v[k]
            y = [z[k] + rng.gauss(0.0, noise * scale[k]) for k in range(d)]
            out.append(f"{frame},{frame / FPS:.6f},{phone}," + ",".join(f"{value:.6f}" for value in y))
        with open(os.path.join(args.out, name[: -len(".align")] + ".track.csv"), "w") as f:
            f.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
