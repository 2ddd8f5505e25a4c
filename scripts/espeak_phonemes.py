#!/usr/bin/env python3
"""Which phonemes can eSpeak NG's voices emit? Reads eSpeak's compiled phoneme tables (phontab in
its data folder) and lists, for each voice's table and the tables it inherits from, every phoneme
mnemonic a phoneme event can carry: all but pauses (SIL whatever their name), stress and tone
marks and virtual phonemes (neither reaches the events).

    scripts/espeak_phonemes.py [--data DIR] [VOICE=TABLE[,TABLE] ...]
        prints one line per mnemonic: the mnemonic, a tab, the voices whose tables hold it
    scripts/espeak_phonemes.py --check docs/PHONES.md
        exits 1, listing them, when a voice's mnemonic has no row in the document's table of
        eSpeak phonemes (rows "| `MNEMONIC` | VOICES | PHONES |"); tests/synth checks the rows'
        phones against the code

Voices (default): fr de es pt it pl cmn ru nl sv tr ja, each with the table its voice file names
(pt: Portugal's and Brazil's).
"""
import argparse
import os
import re
import struct
import sys

DEFAULT_VOICES = {
    "fr": ["fr"], "de": ["de"], "es": ["es"], "pt": ["pt-pt", "pt"], "it": ["it"], "pl": ["pl"],
    "cmn": ["cmn"], "ru": ["ru"], "nl": ["nl"], "sv": ["sv"], "tr": ["tr"], "ja": ["ja"],
}
# PHONEME_TAB.type (eSpeak NG's phoneme.h): what never reaches a phoneme event as a sound.
PAUSE, STRESS, VIRTUAL = 0, 1, 9
DATA_FOLDERS = ["/usr/lib/x86_64-linux-gnu/espeak-ng-data", "/usr/share/espeak-ng-data"]


def read_tables(path):
    """{table name: (parent name or None, [(mnemonic, type)])} from a phontab file."""
    with open(path, "rb") as f:
        data = f.read()
    count, at, tables, names = data[0], 4, {}, []
    for _ in range(count):
        phonemes, includes = data[at], data[at + 1]
        name = data[at + 4:at + 36].split(b"\0")[0].decode()
        at += 36
        entries = []
        for _ in range(phonemes):
            # PHONEME_TAB: mnemonic (up to 4 chars), phflags, program, code, type, start_type,
            # end_type, std_length, length_mod: 16 bytes.
            mnemonic, _, _, _, kind = struct.unpack_from("<IIHBB", data, at)
            at += 16
            text = struct.pack("<I", mnemonic).split(b"\0")[0].decode("latin-1")
            if text:
                entries.append((text, kind))
        names.append(name)
        # `includes` is 1 + the index of the table it inherits from; 0 for the root.
        tables[name] = (names[includes - 1] if includes > 0 else None, entries)
    return tables


def inventory(tables, table):
    """Mnemonics that can reach a phoneme event in `table`: its own, then its ancestors' it does not redefine."""
    seen, found = set(), []
    while table is not None:
        parent, entries = tables[table]
        for mnemonic, kind in entries:
            if mnemonic in seen:
                continue
            seen.add(mnemonic)
            if kind not in (PAUSE, STRESS, VIRTUAL):
                found.append(mnemonic)
        table = parent
    return found


def documented(path):
    """{mnemonic: set of voices} from the rows of the document's eSpeak phoneme table."""
    rows = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            match = re.match(r"^\| (``? ?)(.+?)( ?``?) \| ([a-z ]+) \| ", line)
            if match:
                rows.setdefault(match.group(2), set()).update(match.group(4).split())
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data", default=next((d for d in DATA_FOLDERS if os.path.exists(d)), DATA_FOLDERS[0]))
    parser.add_argument("--check", metavar="DOC")
    parser.add_argument("voices", nargs="*", help="VOICE=TABLE[,TABLE]")
    args = parser.parse_args()
    voices = dict(v.split("=", 1) for v in args.voices) if args.voices else None
    voices = {k: t.split(",") for k, t in voices.items()} if voices else DEFAULT_VOICES
    tables = read_tables(os.path.join(args.data, "phontab"))
    holders = {}
    for voice, names in voices.items():
        for name in names:
            for mnemonic in inventory(tables, name):
                holders.setdefault(mnemonic, [])
                if voice not in holders[mnemonic]:
                    holders[mnemonic].append(voice)
    if args.check:
        rows = documented(args.check)
        missing = [f"{m} ({v})" for m, vs in sorted(holders.items()) for v in vs if v not in rows.get(m, set())]
        if missing:
            print(f"{len(missing)} voice phonemes without a row in {args.check}: " + ", ".join(missing))
            sys.exit(1)
        print(f"all {len(holders)} phonemes of {len(voices)} voices have rows in {args.check}")
        return
    for mnemonic, vs in sorted(holders.items()):
        print(f"{mnemonic}\t{' '.join(vs)}")


if __name__ == "__main__":
    main()
