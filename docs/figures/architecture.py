#!/usr/bin/env python3
"""Draws docs/figures/architecture.svg: the stage libraries and the links between them, read from
the CMake files (src/*/CMakeLists.txt), so that the picture follows the build.

    python3 docs/figures/architecture.py            # from the repository's root
    python3 docs/figures/architecture.py --check    # exit 1 if the SVG is not what the build says

Each box is a stage library (lipmotion_<stage>), placed in the row of its longest chain of
dependencies; an arrow A -> B means A links B. Only the links that no longer path implies are drawn
(a transitive reduction): every stage may use what its arrows reach. Solid arrows are PUBLIC links,
dashed PRIVATE ones.
"""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "docs" / "figures" / "architecture.svg"

# What each stage owns, one short line (the box's second line) and its outside library.
OWNS = {
    "core": ("errors, atomic files, log, threads", ""),
    "media": ("decode audio/video, write MP4", "FFmpeg"),
    "audio": ("MFCC, HTK files", ""),
    "phonetics": ("phones, lexicon, Alignment", ""),
    "track": ("Track, *.track.csv, labels", ""),
    "align": ("GMM-HMM aligner, recognition", ""),
    "face": ("AAM build/fit/render, landmarks", "dlib"),
    "export": ("cues, visemes, blendshapes", ""),
    "dynamics": ("dpds slds brand hmm arhmm", ""),
    "eval": ("cross-validation, measures", ""),
    "synth": ("say, animate", "eSpeak NG"),
    "speaker": ("speaker build", ""),
    "web": ("HTTP daemon, limits, deadlines", "microhttpd"),
    "survey": ("forced-choice test", "SQLite"),
    "serve": ("live page, WebSocket, uploads", ""),
    "app": ("main.cpp, one file per subcommand", "CLI11"),
}


def stage_order():
    text = (ROOT / "CMakeLists.txt").read_text()
    match = re.search(r"set\(LIPMOTION_STAGES ([^)]*)\)", text)
    if not match:
        sys.exit("no LIPMOTION_STAGES in CMakeLists.txt")
    return match.group(1).split()


def links(stage):
    """{dependency: 'PUBLIC' or 'PRIVATE'} of lipmotion_<stage>, from its target_link_libraries."""
    text = (ROOT / "src" / stage / "CMakeLists.txt").read_text()
    result = {}
    for call in re.findall(r"target_link_libraries\(\s*lipmotion_\w+(.*?)\)", text, re.S):
        visibility = "PUBLIC"
        for token in call.split():
            if token in ("PUBLIC", "PRIVATE", "INTERFACE"):
                visibility = token
            elif token.startswith("lipmotion_"):
                result.setdefault(token[len("lipmotion_"):], visibility)
    return result


def main():
    stages = stage_order()
    deps = {s: links(s) for s in stages}
    deps["app"] = {s: "PRIVATE" for s in stages}

    def reach(node, seen=None):
        seen = set() if seen is None else seen
        for d in deps[node]:
            if d not in seen:
                seen.add(d)
                reach(d, seen)
        return seen

    # Transitive reduction: drop A -> B when another dependency of A reaches B.
    drawn = {}
    for node, ds in deps.items():
        drawn[node] = {d: v for d, v in ds.items() if not any(d in reach(o) for o in ds if o != d)}

    depth = {}

    def level(node):
        if node not in depth:
            depth[node] = 1 + max((level(d) for d in deps[node]), default=-1)
        return depth[node]

    for node in deps:
        level(node)
    rows = {}
    for node in ["app"] + stages:
        rows.setdefault(depth[node], []).append(node)

    box_w, box_h, gap_x, gap_y = 200, 62, 70, 70
    width = max(len(r) for r in rows.values()) * (box_w + gap_x) + gap_x
    height = len(rows) * (box_h + gap_y) + gap_y + 50
    pos = {}
    for d, row in rows.items():
        y = height - 40 - (d + 1) * (box_h + gap_y)
        row_w = len(row) * (box_w + gap_x) - gap_x
        for i, node in enumerate(row):
            pos[node] = ((width - row_w) / 2 + i * (box_w + gap_x), y)

    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="DejaVu Sans, Arial, sans-serif">',
        '<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="7" markerHeight="7" '
        'orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z" fill="#555"/></marker></defs>',
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="{width / 2}" y="24" text-anchor="middle" font-size="16" font-weight="bold">'
        'lipmotion: the stage libraries and what each may use</text>',
        f'<text x="{width / 2}" y="42" text-anchor="middle" font-size="12" fill="#444">'
        'arrow: links (may use); dashed: links privately (not passed on to its users)</text>',
    ]
    # Each arrow leaves its box's bottom and enters its target's top at a port spread by the other
    # end's position, so that arrows sharing a box do not overlap.
    incoming = {n: sorted((m for m in drawn if n in drawn[m]), key=lambda m: pos[m][0]) for n in pos}
    for node, ds in drawn.items():
        x1, y1 = pos[node]
        outgoing = sorted(ds, key=lambda d: pos[d][0])
        for d, visibility in ds.items():
            x2, y2 = pos[d]
            sx = x1 + box_w * (outgoing.index(d) + 1) / (len(outgoing) + 1)
            tx = x2 + box_w * (incoming[d].index(node) + 1) / (len(incoming[d]) + 1)
            sy, ty = y1 + box_h, y2
            bend = (ty - sy) * 0.5
            dash = ' stroke-dasharray="6,4"' if visibility == "PRIVATE" else ""
            out.append(
                f'<path d="M {sx:.0f} {sy:.0f} C {sx:.0f} {sy + bend:.0f}, {tx:.0f} {ty - bend:.0f}, {tx:.0f} {ty:.0f}" '
                f'fill="none" stroke="#555" stroke-width="1.3"{dash} marker-end="url(#arrow)"/>')
    for node, (x, y) in pos.items():
        owns, external = OWNS.get(node, ("", ""))
        name = "app/ (lipmotion)" if node == "app" else f"src/{node}/"
        fill = "#fde9c9" if node == "app" else "#dde9f7"
        out.append(f'<rect x="{x:.0f}" y="{y:.0f}" width="{box_w}" height="{box_h}" rx="8" fill="{fill}" fill-opacity="0.8" stroke="#345"/>')
        out.append(f'<text x="{x + box_w / 2:.0f}" y="{y + 20:.0f}" text-anchor="middle" font-size="14" '
                   f'font-weight="bold">{name}</text>')
        out.append(f'<text x="{x + box_w / 2:.0f}" y="{y + 38:.0f}" text-anchor="middle" font-size="11">{owns}</text>')
        if external:
            out.append(f'<text x="{x + box_w / 2:.0f}" y="{y + 54:.0f}" text-anchor="middle" font-size="11" '
                       f'font-style="italic" fill="#733">uses {external}</text>')
    out.append(f'<text x="{width / 2}" y="{height - 14}" text-anchor="middle" font-size="11" fill="#444">'
               'Generated from src/*/CMakeLists.txt by docs/figures/architecture.py; '
               'links implied by a longer path are not drawn.</text>')
    out.append("</svg>")
    svg = "\n".join(out) + "\n"
    if "--check" in sys.argv[1:]:
        if not OUT.exists() or OUT.read_text() != svg:
            sys.exit(f"{OUT.relative_to(ROOT)} is out of date: run python3 docs/figures/architecture.py")
        return
    OUT.write_text(svg)
    print(f"wrote {OUT.relative_to(ROOT)}: {len(stages)} stages, {sum(len(d) for d in drawn.values())} arrows")


if __name__ == "__main__":
    main()
