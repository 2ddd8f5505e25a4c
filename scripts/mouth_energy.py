#!/usr/bin/env python3
"""Does the generated mouth follow the sound? For each sentence, `lipmotion animate --text` makes
the speech and the face track; the script correlates, over the speech frames (phone not SIL),
the mouth opening with the audio energy, and prints Pearson's r per sentence and their mean.

  opening: the inner-lip gap (iBUG points 62 and 66) over the outer eye-corner distance (36 and
           45), from the face model's shape for each frame's parameters (the landmarks the
           renderer draws), in the model's normalised frame (a similarity does not change it).
  energy:  the log RMS (dB) of the synthesised samples inside each frame's interval [k, k+1)/fps.

    scripts/mouth_energy.py [--model M.json] [--aam FACE.aam] [--sentences FILE] [--voice V]
                            [--lipmotion build/lipmotion]
    scripts/mouth_energy.py --real [DIR]   the same measure on real tracks: DIR/tracks/ID.track.csv
                                           with the sound of DIR/video/ID.mpg (default data/grid_s1)
    --lag K                                the opening of frame k + K against the energy of frame k
                                           (K > 0 higher than at 0: the mouth follows the sound late)
    --on-espeak-audio                      the face animated from eSpeak's own wav and phones (`animate
                                           --audio WAV --alignment JSON`): the model's audio conditioning
                                           on a voice it never heard (why `--text` goes without it)
Sentences: one per line (default: scripts/out_of_grammar_sentences.txt).
"""
import argparse
import math
import os
import struct
import subprocess
import sys
import tempfile
import wave

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def read_mouth_geometry(path):
    """The face model's mean shape and its combined -> shape-coordinate basis (docs/FACE_MODEL.md)."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:8] != b"LMAAM\r\n\x1a":
        sys.exit(f"mouth_energy: {path} is not a lipmotion face model")
    at = 8
    (version, points, ns, nt, nc, triangles, texture_size, _, _) = struct.unpack_from("<9I", data, at)
    at += 36
    doubles = struct.unpack_from("<14d", data, at)
    at += 8 * 14
    shape_weight = doubles[8]

    def take(fmt, count):
        nonlocal at
        values = struct.unpack_from(f"<{count}{fmt}", data, at)
        at += struct.calcsize(fmt) * count
        return values

    mean_shape = take("d", 2 * points)
    shape_modes = take("d", 2 * points * ns)  # column-major 2N x ns
    take("d", ns)
    take("i", 3 * triangles)
    take("f", texture_size)
    take("f", texture_size * nt)
    take("d", nt)
    combined = take("d", (ns + nt) * nc)  # column-major (ns + nt) x nc
    rows = ns + nt

    def coordinate_basis(i):
        """Row i of shape_modes * combined[:ns] / shape_weight: coordinate i as a function of c."""
        return [sum(shape_modes[i + 2 * points * m] * combined[m + rows * j] for m in range(ns)) / shape_weight
                for j in range(nc)]

    index = {68: (62, 66, 36, 45), 23: (12, 13, 0, 3)}[points]
    coords = {}
    for point in index:
        for axis in (0, 1):
            i = 2 * point + axis
            coords[i] = (mean_shape[i], coordinate_basis(i))
    return index, coords


def opening(frame, index, coords):
    def point(p):
        return [coords[2 * p + a][0] + sum(b * x for b, x in zip(coords[2 * p + a][1], frame)) for a in (0, 1)]

    top, bottom, left, right = (point(p) for p in index)
    return math.dist(top, bottom) / math.dist(left, right)


def read_track(path):
    fps, phones, frames = 25.0, [], []
    with open(path) as f:
        for line in f:
            if line.startswith("# fps="):
                num, _, den = line.strip()[6:].partition("/")
                fps = float(num) / float(den or 1)
            elif not line.startswith("#") and not line.startswith("frame"):
                fields = line.rstrip("\n").split(",")
                phones.append(fields[2])
                frames.append([float(x) for x in fields[3:]])
    return fps, phones, frames


def frame_energies(path, fps, count):
    with wave.open(path) as w:
        rate, width = w.getframerate(), w.getsampwidth()
        raw = w.readframes(w.getnframes())
    samples = struct.unpack(f"<{len(raw) // width}h", raw)
    energies = []
    for k in range(count):
        chunk = samples[int(k * rate / fps):int((k + 1) * rate / fps)]
        rms = math.sqrt(sum(s * s for s in chunk) / len(chunk)) if chunk else 0.0
        energies.append(20 * math.log10(rms + 1.0))
    return energies


def pearson(x, y):
    n = len(x)
    mx, my = sum(x) / n, sum(y) / n
    sxy = sum((a - mx) * (b - my) for a, b in zip(x, y))
    sxx = sum((a - mx) ** 2 for a in x)
    syy = sum((b - my) ** 2 for b in y)
    return sxy / math.sqrt(sxx * syy) if sxx > 0 and syy > 0 else float("nan")


def measure(geometry, track, audio, label, lag=0):
    fps, phones, frames = read_track(track)
    energies = frame_energies(audio, fps, len(frames))
    speech = [k for k, p in enumerate(phones) if p != "SIL" and 0 <= k + lag < len(frames)]
    r = pearson([opening(frames[k + lag], *geometry) for k in speech], [energies[k] for k in speech])
    print(f"{r:6.3f}  {len(speech):4d} speech frames  {label}")
    return r


def generated(args, geometry, work):
    with open(args.sentences, encoding="utf-8") as f:
        sentences = [line.strip() for line in f if line.strip() and not line.startswith("#")]
    for i, sentence in enumerate(sentences):
        track, audio = os.path.join(work, f"{i}.track.csv"), os.path.join(work, f"{i}.wav")
        alignment = os.path.join(work, f"{i}.json")
        subprocess.run([args.lipmotion, "--quiet", "animate", "--text", sentence, "--model", args.model,
                        "--voice", args.voice, "--track-out", track, "--audio-out", audio,
                        "--alignment-out", alignment], check=True)
        if args.on_espeak_audio:
            subprocess.run([args.lipmotion, "--quiet", "animate", "--audio", audio, "--alignment", alignment,
                            "--model", args.model, "--track-out", track], check=True)
        yield measure(geometry, track, audio, sentence, args.lag)


def real(directory, geometry, work, lag):
    for name in sorted(os.listdir(os.path.join(directory, "tracks"))):
        if not name.endswith(".track.csv"):
            continue
        clip = name[:-len(".track.csv")]
        audio = os.path.join(work, clip + ".wav")
        subprocess.run(["ffmpeg", "-loglevel", "error", "-i", os.path.join(directory, "video", clip + ".mpg"),
                        "-ac", "1", "-ar", "22050", "-c:a", "pcm_s16le", audio], check=True)
        yield measure(geometry, os.path.join(directory, "tracks", name), audio, clip, lag)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default=os.path.join(ROOT, "models/grid_s1/dpds.json"))
    parser.add_argument("--aam", default=os.path.join(ROOT, "models/grid_s1/face.aam"))
    parser.add_argument("--sentences", default=os.path.join(HERE, "out_of_grammar_sentences.txt"))
    parser.add_argument("--voice", default="en-us")
    parser.add_argument("--lipmotion", default=os.path.join(ROOT, "build/lipmotion"))
    parser.add_argument("--real", nargs="?", const=os.path.join(ROOT, "data/grid_s1"), default=None)
    parser.add_argument("--lag", type=int, default=0,
                        help="correlate the opening of frame k + LAG with the energy of frame k")
    parser.add_argument("--on-espeak-audio", action="store_true",
                        help="animate eSpeak's own wav and phones as recorded speech (the audio conditioning)")
    args = parser.parse_args()
    geometry = read_mouth_geometry(args.aam)
    with tempfile.TemporaryDirectory() as work:
        results = list(real(args.real, geometry, work, args.lag) if args.real else generated(args, geometry, work))
    valid = [r for r in results if not math.isnan(r)]
    what = "real tracks" if args.real else os.path.basename(args.model)
    print(f"mean r {sum(valid) / len(valid):.3f} over {len(valid)} sequences ({what})")

if __name__ == "__main__":
    main()
