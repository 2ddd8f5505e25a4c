#!/usr/bin/env python3
"""`lipmotion listen` fed in real time: clips decoded to 16 kHz PCM (ffmpeg), joined into one
stream, written to listen's stdin 10 ms at a time at the pace of the audio; each output line is
timestamped on arrival. Latency = arrival (wall clock, from the first sample written) minus the
phone's end, which includes the decoding lag, the features' lookahead, processing and the pipe.

    bench/listen_realtime.py [--clips N] [--lag 20] [--taskset 0] [--corpus DIR]
"""
import argparse
import os
import statistics
import subprocess
import sys
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--binary", default=os.path.join(ROOT, "build", "lipmotion"))
    parser.add_argument("--corpus", default=os.environ.get("LIPMOTION_GRID_CORPUS", os.path.join(ROOT, "..", "..", "shared", "data", "grid_s1")))
    parser.add_argument("--clips", type=int, default=10)
    parser.add_argument("--lag", type=int, default=20)
    parser.add_argument("--taskset", default=None, help="CPU list to pin listen to, e.g. 0")
    options = parser.parse_args()

    with open(os.path.join(ROOT, "data", "grid_s1", "SPLIT.tsv")) as f:
        ids = [l.split("\t")[0] for l in f if not l.startswith("#") and l.split("\t")[1] == "test"][: options.clips]
    pcm = b"".join(subprocess.run(["ffmpeg", "-v", "error", "-i", os.path.join(options.corpus, "video", i + ".mpg"), "-ac", "1",
                                   "-ar", "16000", "-f", "s16le", "-"], check=True, capture_output=True).stdout for i in ids)
    command = [options.binary, "listen", "--lag", str(options.lag)]
    if options.taskset:
        command = ["taskset", "-c", options.taskset] + command
    listen = subprocess.Popen(command, stdin=subprocess.PIPE, stdout=subprocess.PIPE, bufsize=0)
    arrivals = []

    def read():
        for line in listen.stdout:
            arrivals.append((time.monotonic(), line.decode().split()))

    reader = threading.Thread(target=read)
    reader.start()
    chunk = 320  # 10 ms
    start = time.monotonic()
    for k in range(0, len(pcm), chunk):
        delay = start + (k // 2) / 16000.0 - time.monotonic()
        if delay > 0:
            time.sleep(delay)
        listen.stdin.write(pcm[k : k + chunk])
    ended = time.monotonic() - start
    listen.stdin.close()
    reader.join()
    listen.wait()
    audio = len(pcm) / 2 / 16000.0
    latencies = [t - start - float(fields[1]) for t, fields in arrivals if t - start < ended]
    latencies.sort()
    print(f"{len(ids)} clips, {audio:.1f} s of audio written in {ended:.1f} s; {len(arrivals)} phones, "
          f"{len(latencies)} before the end of the input; latency median {1000 * statistics.median(latencies):.0f} ms, "
          f"95th percentile {1000 * latencies[int(0.95 * (len(latencies) - 1))]:.0f} ms, max {1000 * latencies[-1]:.0f} ms")
    return listen.returncode


if __name__ == "__main__":
    sys.exit(main())
