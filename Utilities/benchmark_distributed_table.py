"""Table of the distributed benchmark, from the run folders of Utilities/benchmark-distributed.sh.

Each folder <out>/n<grid>-p<ranks>/ holds timings.json, piece.<rank> (tets and KiB held before
redistribution), time.<rank> (/usr/bin/time -v of that rank), log.txt (all ranks' stderr with
PARAVIEW_LOG_DATA_MOVEMENT_VERBOSITY and PARAVIEW_LOG_RENDERING_VERBOSITY at INFO) and
image.npy. What is read from where:
- redistribution time: ParaView's scope "Using ordered compositing w/ data redistribution as
  needed" (vtkPVRenderView), only the scopes in which the data delivery manager logged
  "redistribute: ...PhaseSpaceVolumeRepresentation"; the slowest rank, summed over the run;
- tets held per rank after redistribution: the representation's last "DarkSheet brick ...,
  N tets on this rank" line per rank;
- bytes moved per redistribution: tets each rank gained (held after minus held before, from
  piece.<rank>) times the bytes per tet of the pieces before (their GetActualMemorySize). An
  estimate of the payload: DIY serialises the same arrays, headers aside;
- peak RSS: "Maximum resident set size" of /usr/bin/time -v, per rank;
- PSNR: of the screenshot against the 1-rank screenshot and, where the 1-rank run rendered it,
  against DarkSheet's exact reference (8-bit, 255 peak).
Box-path runs (<out>/n<grid>-p<ranks>-boxes/, BuildMesh off; -tetboxes/, BuildMesh on with the
tets drawn as boxes) are compared with the tet path's
1-rank screenshot and reference (n<grid>-p1). There ParaView moves nothing: the
"redistribution" columns are the representation's own step, its scope "DarkSheet box
distribution" (slowest rank) and the box bytes each rank sent to the other ranks (its log
line "DarkSheet Lagrangian boxes: ..."), and the second table gives per rank the boxes, tets
and bytes of points it holds ("holding ... (B bytes)"), in bytes per particle of its share
N^3 / P.
Usage: python3 Utilities/benchmark_distributed_table.py <out>   (numpy only, no ParaView)
"""
import glob
import json
import math
import os
import re
import sys

import numpy as np

ANSI = re.compile(r"\x1b\[[0-9;]*m")
RANK = re.compile(r"\[pvbatch(?:\.(\d+))?\s*\]")  # one rank logs "[pvbatch ]"
SCOPE_OPEN = "{ Using ordered compositing w/ data redistribution as needed"
SCOPE_CLOSE = re.compile(r"\} +([0-9.]+) s: Using ordered compositing w/ data redistribution")
BRICK = re.compile(r"DarkSheet brick (.*), (\d+) tets on this rank")
BOX_SCOPE = re.compile(r"\} +([0-9.]+) s: DarkSheet box distribution")
BOX_LINE = re.compile(r"DarkSheet Lagrangian boxes: edge (\d+) cells, (\d+) cut here, (\d+) bytes sent "
                      r"\((\d+) to other ranks\), (\d+) received; holding (\d+) boxes, (\d+) tets, "
                      r"(\d+) points \((\d+) bytes\)")
RENDER_OPEN = "{ Render(interactive=false"
RENDER_CLOSE = re.compile(r"\} +([0-9.]+) s: Render\(interactive=false")


def parse_log(path):
    """Per rank: redistribution times (s), last tets held, last brick, and the still renders
    as (seconds, seconds of it spent redistributing)."""
    moved, held, bricks, renders = {}, {}, {}, {}
    pending, in_render = {}, {}
    with open(path, errors="replace") as log:
        for line in log:
            line = ANSI.sub("", line)
            m = RANK.search(line)
            if not m:
                continue
            rank = int(m.group(1) or 0)
            if RENDER_OPEN in line:
                in_render[rank] = 0.0
            elif RENDER_CLOSE.search(line):
                renders.setdefault(rank, []).append(
                    (float(RENDER_CLOSE.search(line).group(1)), in_render.pop(rank, 0.0)))
            elif SCOPE_OPEN in line:
                pending[rank] = False
            elif "redistribute: " in line and "PhaseSpaceVolumeRepresentation" in line:
                pending[rank] = True
            elif SCOPE_CLOSE.search(line):
                if pending.pop(rank, False):
                    seconds = float(SCOPE_CLOSE.search(line).group(1))
                    moved.setdefault(rank, []).append(seconds)
                    if rank in in_render:
                        in_render[rank] += seconds
            elif BRICK.search(line):
                b = BRICK.search(line)
                bricks[rank], held[rank] = b.group(1), int(b.group(2))
    return moved, held, bricks, renders


def parse_box_log(path):
    """Per rank: the box distribution times (s), and its last box line's numbers (edge, cut,
    sent, to others, received, boxes, tets, points, bytes)."""
    times, lines = {}, {}
    with open(path, errors="replace") as log:
        for line in log:
            line = ANSI.sub("", line)
            m = RANK.search(line)
            if not m:
                continue
            rank = int(m.group(1) or 0)
            if BOX_SCOPE.search(line):
                times.setdefault(rank, []).append(float(BOX_SCOPE.search(line).group(1)))
            elif BOX_LINE.search(line):
                lines[rank] = tuple(int(v) for v in BOX_LINE.search(line).groups())
    return times, lines


def peak_rss_mib(folder):
    peaks = {}
    for path in glob.glob(os.path.join(folder, "time.*")):
        rank = int(path.rsplit(".", 1)[1])
        with open(path) as f:
            m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", f.read())
        if m:
            peaks[rank] = int(m.group(1)) / 1024.0
    return [peaks[r] for r in sorted(peaks)]


def pieces_before(folder):
    pieces = {}
    for path in glob.glob(os.path.join(folder, "piece.*")):
        with open(path) as f:
            tets, kib = (int(v) for v in f.read().split())
        pieces[int(path.rsplit(".", 1)[1])] = (tets, kib)
    return pieces


def psnr(a, b):
    mse = float(((a.astype(np.float64) - b.astype(np.float64)) ** 2).mean())
    return math.inf if mse == 0 else 10 * math.log10(255.0 ** 2 / mse)


def main(out):
    rows, box_rows = [], []
    folders = sorted(glob.glob(os.path.join(out, "n*-p*")),
                     key=lambda f: (tuple(int(v) for v in re.findall(r"\d+", os.path.basename(f))),
                                    f.endswith("-boxes"), f.endswith("-tetboxes")))
    for folder in folders:
        # The box path's runs: the particle piece (-boxes) or the tets drawn as boxes (-tetboxes).
        label = "tetboxes" if folder.endswith("-tetboxes") else "boxes" if folder.endswith("-boxes") else ""
        boxes = bool(label)
        tjson = os.path.join(folder, "timings.json")
        if not os.path.exists(tjson):
            print(f"{folder}: no timings.json (the run failed: see {folder}/log.txt)")
            continue
        with open(tjson) as f:
            t = json.load(f)
        grid, ranks = t["grid"], t["ranks"]
        moved, held, bricks, renders = parse_log(os.path.join(folder, "log.txt"))
        if boxes:
            box_times, box_lines = parse_box_log(os.path.join(folder, "log.txt"))
            # The representation's own step stands where ParaView's redistribution would.
            moved = box_times
            if len(box_lines) == ranks:
                held = {r: v[6] for r, v in box_lines.items()}
            box_rows.append((grid, ranks, label, box_lines))
        before = pieces_before(folder)
        tets_before = sum(v[0] for v in before.values())
        bytes_per_tet = (sum(v[1] for v in before.values()) * 1024.0 / tets_before
                         if tets_before else float("nan"))
        redistributions = max((len(v) for v in moved.values()), default=0)
        redistribution_s = max((sum(v) for v in moved.values()), default=0.0)
        if boxes and ranks > 1 and len(held) == ranks:
            total_held = sum(held.values())
            moved_mib = sum(v[3] for v in box_lines.values()) / 2 ** 20
            duplication = total_held / t["tets"]
        elif ranks > 1 and len(held) == ranks:
            total_held = sum(held.values())
            gained = sum(max(0, held[r] - before.get(r, (0, 0))[0]) for r in held)
            moved_mib = gained * bytes_per_tet / 2 ** 20
            duplication = total_held / t["tets"]
        else:
            total_held, moved_mib, duplication = t["tets"], 0.0, 1.0
        image = np.load(os.path.join(folder, "image.npy"))
        one = os.path.join(out, f"n{grid}-p1")
        vs_one = psnr(image, np.load(os.path.join(one, "image.npy"))) \
            if os.path.exists(os.path.join(one, "image.npy")) else float("nan")
        ref_path = os.path.join(one, "reference.npy")
        vs_ref = psnr(image, np.load(ref_path)) if os.path.exists(ref_path) else float("nan")
        # The last still render of rank 0 (the second screenshot), less what it spent moving data.
        # (A run without a render scope in its log falls back on its screenshot's time.)
        last = renders.get(0, [(t["still_frame_s"], 0.0)])[-1]
        frame_s = last[0] - last[1]
        rows.append((grid, f"{ranks} {label}" if boxes else ranks, t, tets_before, bytes_per_tet,
                     redistributions, redistribution_s,
                     total_held, duplication, moved_mib, peak_rss_mib(folder), vs_one, vs_ref,
                     frame_s))
        for r in sorted(bricks):
            print(f"  n{grid} p{ranks} {label or 'tets'} rank {r}: before "
                  f"{before.get(r, (0, 0))[0]} tets, after {held.get(r, 0)} tets, brick {bricks[r]}")

    print()
    print("| n^3 | ranks | engine | generate s | 1st screenshot s (incl. redistribution) | "
          "redistributions x s | tets held (sum) | duplication | moved MiB per redistribution | "
          "2nd screenshot s | its render less redistribution s | "
          "peak RSS per rank MiB | PSNR vs 1 rank dB | PSNR vs exact dB |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (grid, ranks, t, tets_before, bpt, nred, red_s, held, dup, moved, rss, v1, vr,
         frame_s) in rows:
        print(f"| {grid}^3 | {ranks} | {t['engine']} | {t['generate_s']:.2f} | "
              f"{t['first_screenshot_s']:.1f} | {nred} x {red_s / max(nred, 1):.1f} | {held} | "
              f"{dup:.4f} | {moved:.0f} | {t['still_frame_s']:.1f} | {frame_s:.1f} | "
              f"{' / '.join(f'{v:.0f}' for v in rss)} | {v1:.1f} | {vr:.1f} |")
    if box_rows:
        print()
        print("| n^3 | ranks | box edge (cells) | boxes held per rank | tets held per rank | "
              "box points per rank MiB | B per particle of the rank's share N^3/P | "
              "box MiB sent to other ranks, per rank |")
        print("|---|---|---|---|---|---|---|---|")
        for grid, ranks, label, lines in box_rows:
            share = grid ** 3 / ranks
            rs = sorted(lines)
            print(f"| {grid}^3 | {ranks} {label} | {lines[rs[0]][0] if rs else '-'} | "
                  f"{' / '.join(str(lines[r][5]) for r in rs)} | "
                  f"{' / '.join(str(lines[r][6]) for r in rs)} | "
                  f"{' / '.join(f'{lines[r][8] / 2 ** 20:.1f}' for r in rs)} | "
                  f"{' / '.join(f'{lines[r][8] / share:.1f}' for r in rs)} | "
                  f"{' / '.join(f'{lines[r][3] / 2 ** 20:.1f}' for r in rs)} |")
    for (grid, ranks, t, tets_before, bpt, *_rest) in rows:
        if ranks == 1:
            print(f"\nn{grid}: {t['tets']} tets, {bpt:.1f} B/tet in memory before redistribution; "
                  f"exact reference {t.get('reference_s', float('nan')):.1f} s")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "benchmark-distributed")
