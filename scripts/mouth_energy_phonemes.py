#!/usr/bin/env python3
"""Where do the generated mouth and the sound disagree? scripts/mouth_energy.py's measure split by
the eSpeak phoneme each speech frame lies in: Pearson's r over the speech frames is
1 - sum((zo - ze)^2) / (2 N), with zo and ze the frames' opening and energy standardised within
the sentence, so each phoneme's share of that sum says how much it costs the correlation. The
phonemes and their times come from eSpeak NG's own phoneme events (libespeak-ng, as `animate`
speaks: same voice, default rate), the phones from `animate`'s track.

    scripts/mouth_energy_phonemes.py --voice pt --sentences scripts/sentences/dev/pt.txt [--top 25]

Per phoneme (mnemonic -> the track's phone): frames, mean zo, mean ze, and its cost (share of the
summed squared disagreement, in units of r) against its frame share times (1 - r).
"""
import argparse
import collections
import ctypes
import math
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import mouth_energy  # noqa: E402  (the measure itself: one way to compute it)

PHONEME_EVENT, TERMINATED = 7, 0


class EspeakEvent(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("unique_identifier", ctypes.c_uint), ("text_position", ctypes.c_int),
                ("length", ctypes.c_int), ("audio_position", ctypes.c_int), ("sample", ctypes.c_int),
                ("user_data", ctypes.c_void_p), ("id", ctypes.c_char * 8)]


CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(EspeakEvent))


class Espeak:
    """eSpeak NG's phoneme events for a text: [(sample, mnemonic)] in time order."""

    def __init__(self, voice):
        self.lib = ctypes.CDLL("libespeak-ng.so.1")
        self.rate = self.lib.espeak_Initialize(2, 0, None, 0x0001 | 0x8000)  # synchronous, phoneme events
        self.events = []
        self.callback = CALLBACK(self.on_synthesis)
        self.lib.espeak_SetSynthCallback(self.callback)
        if self.lib.espeak_SetVoiceByName(voice.encode()) != 0:
            sys.exit(f"mouth_energy_phonemes: eSpeak has no voice {voice}")

    def on_synthesis(self, wav, count, events):
        i = 0
        while events[i].type != TERMINATED:
            if events[i].type == PHONEME_EVENT:
                self.events.append((events[i].sample, events[i].id.decode(errors="replace")))
            i += 1
        return 0

    def phonemes(self, text):
        self.events = []
        data = text.encode() + b"\0"
        self.lib.espeak_ng_Synthesize(data, len(data), 0, 1, 0, 0x1, None, None)  # POS_CHARACTER, UTF-8
        return sorted(self.events)


def frame_phonemes(events, rate, fps, count):
    labels = []
    for k in range(count):
        sample = (k + 0.5) / fps * rate
        current = "_"
        for at, name in events:
            if at > sample:
                break
            current = name
        labels.append(current)
    return labels


def standardised(values):
    n = len(values)
    mean = sum(values) / n
    sd = math.sqrt(sum((v - mean) ** 2 for v in values) / n)
    return [(v - mean) / sd if sd > 0 else 0.0 for v in values]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--model", default=os.path.join(mouth_energy.ROOT, "models/grid_s1/dpds.json"))
    parser.add_argument("--aam", default=os.path.join(mouth_energy.ROOT, "models/grid_s1/face.aam"))
    parser.add_argument("--sentences", required=True)
    parser.add_argument("--voice", default="en-us")
    parser.add_argument("--lipmotion", default=os.path.join(mouth_energy.ROOT, "build/lipmotion"))
    parser.add_argument("--top", type=int, default=25)
    args = parser.parse_args()
    geometry = mouth_energy.read_mouth_geometry(args.aam)
    espeak = Espeak(args.voice)
    with open(args.sentences, encoding="utf-8") as f:
        sentences = [line.strip() for line in f if line.strip() and not line.startswith("#")]
    stats = collections.defaultdict(lambda: [0, 0.0, 0.0, 0.0])  # frames, sum zo, sum ze, sum (zo - ze)^2
    total_frames, rs = 0, []
    with tempfile.TemporaryDirectory() as work:
        for i, sentence in enumerate(sentences):
            track, audio = os.path.join(work, f"{i}.track.csv"), os.path.join(work, f"{i}.wav")
            subprocess.run([args.lipmotion, "--quiet", "animate", "--text", sentence, "--model", args.model, "--voice",
                            args.voice, "--track-out", track, "--audio-out", audio], check=True)
            fps, phones, frames = mouth_energy.read_track(track)
            energies = mouth_energy.frame_energies(audio, fps, len(frames))
            labels = frame_phonemes(espeak.phonemes(sentence), espeak.rate, fps, len(frames))
            speech = [k for k, p in enumerate(phones) if p != "SIL"]
            zo = standardised([mouth_energy.opening(frames[k], *geometry) for k in speech])
            ze = standardised([energies[k] for k in speech])
            rs.append(sum(a * b for a, b in zip(zo, ze)) / len(speech))
            for k, o, e in zip(speech, zo, ze):
                s = stats[(labels[k], phones[k])]
                s[0] += 1
                s[1] += o
                s[2] += e
                s[3] += (o - e) ** 2
            total_frames += len(speech)
    mean_r = sum(rs) / len(rs)
    pooled_cost = sum(s[3] for s in stats.values()) / (2 * total_frames)
    print(f"mean r {mean_r:.3f} over {len(rs)} sentences; pooled 1 - r {pooled_cost:.3f} over {total_frames} frames")
    print(f"{'phoneme':>8} {'phone':>5} {'frames':>6} {'zo':>6} {'ze':>6} {'cost':>6} {'share':>6} {'excess':>7}")
    rows = []
    for (name, phone), (n, so, se, sq) in stats.items():
        cost = sq / (2 * total_frames)
        share = pooled_cost * n / total_frames
        rows.append((cost - share, name, phone, n, so / n, se / n, cost, share))
    for excess, name, phone, n, zo, ze, cost, share in sorted(rows, reverse=True)[:args.top]:
        print(f"{name:>8} {phone:>5} {n:6d} {zo:6.2f} {ze:6.2f} {cost:6.3f} {share:6.3f} {excess:7.3f}")


if __name__ == "__main__":
    main()
