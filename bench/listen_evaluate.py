#!/usr/bin/env python3
"""Live recognition (`lipmotion listen`) against offline `recognize` on the held-out GRID s1 clips.

Both are scored as `aligner evaluate` scores recognition: the phone error rate (edit distance over
the phones other than SIL) against the phones of the forced alignment of the clip's transcript.
For `listen`, also the latency of every phone decided before the end of the input (the audio time
at which its line could be written, from `listen --report`, minus its end) and the CPU time per
second of audio. Usage:

    bench/listen_evaluate.py [--lag 10 20 40] [--listen-args "..."] [--corpus DIR] [--jobs 2] [--joined]

--joined also feeds the 80 clips as one stream (decoded to 16 kHz PCM by ffmpeg, back to back,
on listen's stdin, the cepstral mean never reset) and scores each clip's stretch of the output
(phones assigned to clips by their midpoints). --start-in-speech cuts each clip's opening
silence (16 kHz WAV from the forced alignment's first phone other than SIL, by ffmpeg), the worst
case for the causal mean's prior, and scores listen and offline recognize on the cut clips.
--digital-silence feeds each clip as 16 kHz PCM (ffmpeg) on listen's stdin as it is and with exact
zeros added, as scripts/digital_silence_figures does for align: 1 s before it, 0.5 s halfway into
its leading silence (on a 10 ms boundary), 1 s after it; scored per variant and lag as above.
Every listen line also counts the phones the score check refused (written as SIL). --signals runs
listen on 3 s of signals that are not the speaker's speech (white noise, a 440 Hz tone, a
frequency sweep, clicks, eSpeak NG's voice from `lipmotion say`), with and without the check.
"""
import argparse
import concurrent.futures
import json
import math
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def edit_distance(a, b):
    row = list(range(len(b) + 1))
    for i in range(1, len(a) + 1):
        diagonal, row[0] = row[0], i
        for j in range(1, len(b) + 1):
            up = row[j]
            row[j] = min(row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1]))
            diagonal = up
    return row[len(b)]


def speech(phones):
    return [p for p in phones if p != "SIL"]


def json_phones(path):
    with open(path) as f:
        return [p["phone"] for p in json.load(f)["phones"]]


def run(args):
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)


def percentile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(round(q * (len(values) - 1))))]


def timed_listen(options, lag, report, args, stdin=None):
    """listen's report of one run (with `args`, PCM `stdin` when given) and its wall time."""
    start = time.monotonic()
    subprocess.run([options.binary, "listen", "--aligner", options.aligner, "--lag", str(lag), "--report", report] + args
                   + options.listen_args.split(), input=stdin, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = time.monotonic() - start
    with open(report) as f:
        return json.load(f), wall


def summary(label, reports, references, truth_count):
    """One line for listen's reports (clip id -> (report, wall seconds)): PER, latency, speed."""
    errors = 0
    latencies, speech_latencies = [], []
    audio = cpu = wall = forced = frames = refused = 0.0
    for i, (report, seconds) in reports.items():
        errors += edit_distance(references[i][0], speech([p["phone"] for p in report["phones"]]))
        latencies += [p["decided_at"] - p["end"] for p in report["phones"] if not p["at_end"]]
        speech_latencies += [p["decided_at"] - p["end"] for p in report["phones"] if not p["at_end"] and p["phone"] != "SIL"]
        audio += report["audio_seconds"]
        cpu += report["cpu_seconds"]
        wall += seconds
        forced += report["forced_decisions"]
        frames += report["frames"]
        refused += sum(p.get("refused", False) for p in report["phones"])
    margins = [r["score_check"]["lowest_margin"] for r, _ in reports.values()
               if (r.get("score_check") or {}).get("lowest_margin") is not None]
    return (f"{label}: PER {100.0 * errors / truth_count:.1f}%, latency median "
            f"{1000 * statistics.median(latencies):.0f} ms, 95th percentile {1000 * percentile(latencies, 0.95):.0f} ms, "
            f"max {1000 * max(latencies):.0f} ms ({len(latencies)} lines; phones other than SIL: median "
            f"{1000 * statistics.median(speech_latencies):.0f} ms, 95th percentile "
            f"{1000 * percentile(speech_latencies, 0.95):.0f} ms, max {1000 * max(speech_latencies):.0f} ms); forced "
            f"decisions on {100 * forced / frames:.1f}% of frames; {refused:.0f} phones refused by the score check"
            f"{f' (lowest margin {min(margins):.1f})' if margins else ''}; CPU "
            f"{cpu:.2f} s for {audio:.1f} s of audio ({audio / cpu:.0f}x real time, model loading and decoding "
            f"included); wall {wall:.1f} s for the {len(reports)} processes")


def signals(options):
    """Phones listen writes for signals that are not the speaker's speech, with and without the check."""
    work = options.work or tempfile.mkdtemp(prefix="listen_signals_")
    os.makedirs(work, exist_ok=True)
    rate, n = 16000, 48000
    noise = random.Random(1)
    made = {"white noise (sd 3000)": [noise.gauss(0, 3000) for _ in range(n)],
            "440 Hz tone": [8000 * math.sin(2 * math.pi * 440 * i / rate) for i in range(n)],
            "sweep 100 Hz rising": [8000 * math.sin(2 * math.pi * (100 * i / rate + 1000 * (i / rate) ** 2)) for i in range(n)],
            "clicks (20/s)": [20000 if i % 800 == 0 else noise.gauss(0, 10) for i in range(n)]}
    paths = {}
    for name, samples in made.items():
        pcm = b"".join(int(max(-32768, min(32767, round(x)))).to_bytes(2, "little", signed=True) for x in samples)
        paths[name] = (pcm, [])
    espeak = os.path.join(work, "espeak.wav")
    subprocess.run([options.binary, "say", "Place green with q seven again, bin blue at f two now.", "-o", espeak], check=True,
                   capture_output=True)
    paths["eSpeak NG's voice"] = (None, ["--input", espeak])
    for name, (pcm, args) in paths.items():
        line = name
        for check in ([], ["--no-score-check"]):
            report = os.path.join(work, "signal.report.json")
            subprocess.run([options.binary, "listen", "--aligner", options.aligner, "--report", report] + args + check +
                           options.listen_args.split(), input=pcm, check=True, capture_output=True)
            with open(report) as f:
                result = json.load(f)
            phones = [p for p in result["phones"] if p["phone"] != "SIL"]
            if check:
                line += f"; without it {len(phones)}"
            else:
                score = result["score_check"]
                line += (f": {len(phones)} phones other than SIL with the check ({score['refused_phones']} refused, lowest "
                         f"margin {score['lowest_margin']:.1f} to the threshold, {score['threshold']:.1f} for a full window)")
        print(line)
    return 0


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--binary", default=os.path.join(ROOT, "build", "lipmotion"))
    parser.add_argument("--corpus", default=os.environ.get("LIPMOTION_GRID_CORPUS", os.path.join(ROOT, "..", "..", "shared", "data", "grid_s1")))
    parser.add_argument("--aligner", default=os.path.join(ROOT, "models", "grid_s1", "aligner.hmm"))
    parser.add_argument("--lag", type=int, nargs="+", default=[10, 20, 40])
    parser.add_argument("--listen-args", default="", help="more options for listen, e.g. '--cmn-prior-frames 0'")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--joined", action="store_true", help="also one stream of all the clips on stdin")
    parser.add_argument("--start-in-speech", action="store_true", help="also clips cut to start at the first phone")
    parser.add_argument("--digital-silence", action="store_true", help="also the clips with exact zeros added, on stdin")
    parser.add_argument("--signals", action="store_true", help="only: listen on signals that are not speech, or another voice")
    parser.add_argument("--work", default=None, help="folder for the forced and offline results (reused)")
    options = parser.parse_args()

    if options.signals:
        return signals(options)
    with open(os.path.join(ROOT, "data", "grid_s1", "SPLIT.tsv")) as f:
        ids = [line.split("\t")[0] for line in f if not line.startswith("#") and line.split("\t")[1] == "test"]
    work = options.work or tempfile.mkdtemp(prefix="listen_evaluate_")
    os.makedirs(work, exist_ok=True)
    video = lambda i: os.path.join(options.corpus, "video", i + ".mpg")
    transcript = lambda i: os.path.join(options.corpus, "align", i + ".align")

    def offline(i):
        forced, recognized = os.path.join(work, i + ".forced.json"), os.path.join(work, i + ".recognized.json")
        if not os.path.exists(forced):
            run([options.binary, "align", video(i), "--transcript", transcript(i), "--aligner", options.aligner, "-o", forced])
        if not os.path.exists(recognized):
            run([options.binary, "recognize", video(i), "--aligner", options.aligner, "-o", recognized])
        return speech(json_phones(forced)), speech(json_phones(recognized))

    with concurrent.futures.ThreadPoolExecutor(options.jobs) as pool:
        references = dict(zip(ids, pool.map(offline, ids)))
    truth_count = sum(len(t) for t, _ in references.values())
    offline_errors = sum(edit_distance(t, r) for t, r in references.values())
    print(f"{len(ids)} test clips, {truth_count} reference phones (forced alignment, SIL excluded)")
    print(f"offline recognize: PER {100.0 * offline_errors / truth_count:.1f}%")

    for lag in options.lag:
        def live(i):
            return timed_listen(options, lag, os.path.join(work, f"{i}.lag{lag}.report.json"), ["--input", video(i)])

        with concurrent.futures.ThreadPoolExecutor(options.jobs) as pool:
            results = dict(zip(ids, pool.map(live, ids)))
        print(summary(f"listen --lag {lag} {options.listen_args}", results, references, truth_count))
    if options.joined:
        pcm = [subprocess.run(["ffmpeg", "-v", "error", "-i", video(i), "-ac", "1", "-ar", "16000", "-f", "s16le", "-"],
                              check=True, capture_output=True).stdout for i in ids]
        starts = [0.0]
        for clip in pcm:
            starts.append(starts[-1] + len(clip) / 2 / 16000.0)
        for lag in options.lag:
            report = os.path.join(work, f"joined.lag{lag}.report.json")
            run_start = time.monotonic()
            subprocess.run([options.binary, "listen", "--aligner", options.aligner, "--lag", str(lag), "--report", report]
                           + options.listen_args.split(), input=b"".join(pcm), check=True, stdout=subprocess.DEVNULL)
            wall = time.monotonic() - run_start
            with open(report) as f:
                result = json.load(f)
            by_clip = [[] for _ in ids]
            for p in result["phones"]:
                middle = (p["start"] + p["end"]) / 2
                k = max(j for j in range(len(ids)) if starts[j] <= middle)
                by_clip[min(k, len(ids) - 1)].append(p["phone"])
            errors = sum(edit_distance(references[i][0], speech(by_clip[k])) for k, i in enumerate(ids))
            print(f"joined stream of {starts[-1]:.1f} s, listen --lag {lag} {options.listen_args}: PER "
                  f"{100.0 * errors / truth_count:.1f}%; CPU {result['cpu_seconds']:.2f} s "
                  f"({starts[-1] / result['cpu_seconds']:.0f}x real time), wall {wall:.2f} s")
    if options.digital_silence:
        rate, zero = 16000, b"\0\0"

        def variants(i):
            sound = subprocess.run(["ffmpeg", "-v", "error", "-i", video(i), "-ac", "1", "-ar", str(rate), "-f", "s16le", "-"],
                                   check=True, capture_output=True).stdout
            with open(os.path.join(work, i + ".forced.json")) as f:
                onset = next(p["start"] for p in json.load(f)["phones"] if p["phone"] != "SIL")
            middle = int(onset / 2 / 0.01) * rate // 100 * 2  # bytes, on a 10 ms frame boundary
            return {"as decoded": sound, "1 s of zeros before": zero * rate + sound,
                    "0.5 s inside the leading silence": sound[:middle] + zero * (rate // 2) + sound[middle:],
                    "1 s of zeros after": sound + zero * rate}

        with concurrent.futures.ThreadPoolExecutor(options.jobs) as pool:
            pcm = dict(zip(ids, pool.map(variants, ids)))
        for lag in options.lag:
            for name in pcm[ids[0]]:
                def live_pcm(i):
                    report = os.path.join(work, f"{i}.{name.replace(' ', '_')}.lag{lag}.report.json")
                    return timed_listen(options, lag, report, [], pcm[i][name])

                with concurrent.futures.ThreadPoolExecutor(options.jobs) as pool:
                    results = dict(zip(ids, pool.map(live_pcm, ids)))
                print(summary(f"{name}, listen --lag {lag} {options.listen_args}", results, references, truth_count))
    if options.start_in_speech:
        def cut(i):
            with open(os.path.join(work, i + ".forced.json")) as f:
                onset = next(p["start"] for p in json.load(f)["phones"] if p["phone"] != "SIL")
            wav = os.path.join(work, i + ".cut.wav")
            run(["ffmpeg", "-v", "error", "-y", "-i", video(i), "-ss", f"{onset:.3f}", "-ac", "1", "-ar", "16000", wav])
            recognized = os.path.join(work, i + ".cut.recognized.json")
            run([options.binary, "recognize", wav, "--aligner", options.aligner, "-o", recognized])
            lines = subprocess.run([options.binary, "listen", "--input", wav, "--aligner", options.aligner, "--lag",
                                    str(options.lag[0])] + options.listen_args.split(), check=True, capture_output=True,
                                   text=True).stdout.split("\n")
            live = [l.split()[2] for l in lines if l.strip()]
            return speech(json_phones(recognized)), speech(live)

        with concurrent.futures.ThreadPoolExecutor(options.jobs) as pool:
            results = dict(zip(ids, pool.map(cut, ids)))
        offline_cut = sum(edit_distance(references[i][0], r[0]) for i, r in results.items())
        live_cut = sum(edit_distance(references[i][0], r[1]) for i, r in results.items())
        print(f"clips cut to start in speech: offline recognize PER {100.0 * offline_cut / truth_count:.1f}%, "
              f"listen --lag {options.lag[0]} {options.listen_args}: PER {100.0 * live_cut / truth_count:.1f}%")
    return 0


if __name__ == "__main__":
    sys.exit(main())
