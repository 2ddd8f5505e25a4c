#!/usr/bin/env python3
"""Do the phones follow the sound, before any face model? For each sentence, `lipmotion say`
speaks it and writes its alignment; the script correlates, over the frames whose phone is not
SIL, each frame's phone's openness (the articulatory table of docs/PHONES.md) with the log RMS
energy of the speech in the frame, and prints the mean r over the sentences: the bound that the
phone mapping sets on scripts/mouth_energy.py's measure of the generated mouth.

    scripts/phone_openness_energy.py --voice fr --sentences scripts/sentences/fr.txt
Sentences: one per line, lines starting with '#' skipped (default: scripts/out_of_grammar_sentences.txt).
"""
import argparse
import json
import os
import re
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import mouth_energy  # noqa: E402  (frame energies and Pearson's r, one way to compute them)


def openness_table(doc):
    """{phone: openness} from the articulatory table of docs/PHONES.md."""
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    rows = re.finditer(r"^\| ([A-Z]+) \| [\d.]+ \| [\d.]+ \| ([\d.]+) \|", text, re.M)
    return {m.group(1): float(m.group(2)) for m in rows}


def frame_phones(alignment, fps):
    """The phone at each frame's centre, from an alignment's words (SIL between them)."""
    phones = [p for w in alignment["words"] for p in w["phones"]]
    count = int(alignment["duration"] * fps)
    labels = []
    for k in range(count):
        t = (k + 0.5) / fps
        labels.append(next((p["phone"] for p in phones if p["start"] <= t < p["end"]), "SIL"))
    return labels


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--voice", default="en-us")
    parser.add_argument("--sentences", default=os.path.join(HERE, "out_of_grammar_sentences.txt"))
    parser.add_argument("--lipmotion", default=os.path.join(ROOT, "build/lipmotion"))
    args = parser.parse_args()
    openness = openness_table(os.path.join(ROOT, "docs/PHONES.md"))
    with open(args.sentences, encoding="utf-8") as f:
        sentences = [line.strip() for line in f if line.strip() and not line.startswith("#")]
    results = []
    with tempfile.TemporaryDirectory() as work:
        wav, aligned = os.path.join(work, "s.wav"), os.path.join(work, "s.json")
        for sentence in sentences:
            subprocess.run([args.lipmotion, "--quiet", "say", sentence, "--voice", args.voice, "-o", wav,
                            "--alignment", aligned], check=True)
            with open(aligned, encoding="utf-8") as f:
                labels = frame_phones(json.load(f), 25.0)
            energies = mouth_energy.frame_energies(wav, 25.0, len(labels))
            speech = [k for k, p in enumerate(labels) if p != "SIL"]
            r = mouth_energy.pearson([openness[labels[k]] for k in speech], [energies[k] for k in speech])
            print(f"{r:6.3f}  {len(speech):4d} speech frames  {sentence}")
            results.append(r)
    print(f"mean r {sum(results) / len(results):.3f} over {len(results)} sentences ({args.voice}, phone openness)")


if __name__ == "__main__":
    main()
