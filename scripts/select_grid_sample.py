#!/usr/bin/env python3
"""Fixes, once, lipmotion's split of the 400 GRID s1 clips and copies the embedded sample.

- data/grid_s1/SPLIT.tsv: every clip's role. 'test' clips (80, 20%) are never used to train the
  shipped models; all accuracy figures are measured on them. The other 320 are 'train'.
- data/grid_s1/{video,align}: the embedded sample, 30 of the test clips chosen greedily so that
  all 51 GRID words occur, for the demo and the test suite (which must not need ../shared).

Deterministic: the same corpus gives the same split (seed 2007). Run from the repository root:
    scripts/select_grid_sample.py ../shared/data/grid_s1
"""
import random
import shutil
import sys
from pathlib import Path

SAMPLE_SIZE = 30
TEST_SIZE = 80
SEED = 2007


def words_of(align_file: Path) -> list[str]:
    words = []
    for line in align_file.read_text().splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[2] not in ("sil", "sp"):
            words.append(parts[2])
    return words


def main() -> None:
    corpus = Path(sys.argv[1] if len(sys.argv) > 1 else "../shared/data/grid_s1")
    ids = sorted(p.stem for p in (corpus / "align").glob("*.align"))
    words = {i: set(words_of(corpus / "align" / f"{i}.align")) for i in ids}
    vocabulary = set().union(*words.values())
    rng = random.Random(SEED)
    order = ids[:]
    rng.shuffle(order)

    # Greedy cover of the vocabulary (ties broken by the seeded order), then filled to 30.
    sample, covered = [], set()
    while covered != vocabulary:
        best = max(order, key=lambda i: (len(words[i] - covered), -order.index(i)))
        sample.append(best)
        covered |= words[best]
    for i in order:
        if len(sample) >= SAMPLE_SIZE:
            break
        if i not in sample:
            sample.append(i)
    test = list(sample)
    for i in order:
        if len(test) >= TEST_SIZE:
            break
        if i not in test:
            test.append(i)

    out = Path("data/grid_s1")
    (out / "video").mkdir(parents=True, exist_ok=True)
    (out / "align").mkdir(parents=True, exist_ok=True)
    for i in sorted(sample):
        shutil.copy2(corpus / "video" / f"{i}.mpg", out / "video" / f"{i}.mpg")
        shutil.copy2(corpus / "align" / f"{i}.align", out / "align" / f"{i}.align")
    shutil.copy2(corpus / "ATTRIBUTION.md", out / "ATTRIBUTION.md")
    with open(out / "SPLIT.tsv", "w") as f:
        f.write("# lipmotion's fixed split of GRID s1 (scripts/select_grid_sample.py, seed 2007)\n")
        f.write("# id\trole\tembedded\n")
        for i in ids:
            role = "test" if i in test else "train"
            f.write(f"{i}\t{role}\t{'yes' if i in sample else 'no'}\n")
    print(f"{len(vocabulary)} words; sample {len(sample)} clips; test {len(test)}; train {len(ids) - len(test)}")


if __name__ == "__main__":
    main()
