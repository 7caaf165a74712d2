#!/usr/bin/env python3
"""Sums the RAW lines of several parts of bench/line/study_line_rendered (run with different
first_trial on several cores) into the study's Markdown tables.

    merge_study_line_rendered.py part1.md part2.md ...
"""
import math
import sys
from collections import defaultdict


def main(paths):
    names = {}
    est = defaultdict(list)  # index -> [(e0..e5, pred_rot, pred_tr, sigma0, ms)]
    crb = []  # (pt_rot, pt_tr, disc_rot, disc_tr, sigma_edge, sigma_grey)
    cls = defaultdict(lambda: [0] + [0.0] * 8)
    for path in paths:
        with open(path) as f:
            for line in f:
                if not line.startswith("RAW "):
                    continue
                kind, rest = line[4:].rstrip("\n").split(" ", 1)
                if kind == "name":
                    i, name = rest.split(" ", 1)
                    names[int(i)] = name
                elif kind == "est":
                    v = rest.split()
                    est[int(v[1])].append([float(x) for x in v[2:]])
                elif kind == "crb":
                    crb.append([float(x) for x in rest.split()[1:]])
                elif kind == "cls":
                    key, v = rest.split("|", 1)
                    v = v.split()
                    c = cls[key]
                    c[0] += int(v[0])
                    for k in range(8):
                        c[k + 1] += float(v[k + 1])
    n = len(crb)

    def rms(xs):
        return math.sqrt(sum(x * x for x in xs) / len(xs)) if xs else 0.0

    print(f"{n} trials\n")
    print("| points | n | detected − centroid: mean u | mean v | RMS u | RMS v "
          "| centroid − projected centre: mean u | mean v | RMS |")
    print("|---|---|---|---|---|---|---|---|---|")
    for key in sorted(cls):
        c = cls[key]
        m = c[0]
        print(f"| {key} | {m} | {c[1] / m:+.4f} | {c[2] / m:+.4f} | {math.sqrt(c[3] / m):.4f} "
              f"| {math.sqrt(c[4] / m):.4f} | {c[5] / m:+.4f} | {c[6] / m:+.4f} "
              f"| {math.sqrt((c[7] + c[8]) / m):.4f} |")
    sig_e = rms([c[4] for c in crb])
    sig_g = rms([c[5] for c in crb])
    print(f"\nDetector noise per coordinate: edge ellipse {sig_e:.4f} px, grey moments "
          f"{sig_g:.4f} px.\n")
    crb_rot, crb_tr = rms([c[2] for c in crb]), rms([c[3] for c in crb])
    print("| estimator | rotation RMS (″) | translation RMS (mm) | ÷ bound (rot, tr) "
          "| predicted 1σ (″, mm) | mean rotation error x, y, z (″) "
          "| mean translation error x, y, z (mm) | σ0 (px) | solve (ms) |")
    print("|---|---|---|---|---|---|---|---|---|")
    for i in sorted(est):
        rows = est[i]
        r = rms([math.sqrt(sum(x * x for x in e[0:3])) for e in rows])
        t = rms([math.sqrt(sum(x * x for x in e[3:6])) for e in rows])
        mean = [sum(e[k] for e in rows) / len(rows) for k in range(6)]
        grey = "grey" in names.get(i, "")
        # The bound scales with the noise: grey-moment centres against their own noise.
        scale = sig_g / sig_e if grey else 1.0
        print(f"| {names.get(i, i)}{'' if len(rows) == n else f' ({n - len(rows)} failed)'} "
              f"| {r:.2f} | {t:.4f} | {r / (crb_rot * scale):.2f}, {t / (crb_tr * scale):.2f} "
              f"| {rms([e[6] for e in rows]):.2f}, {rms([e[7] for e in rows]):.4f} "
              f"| {mean[0]:+.2f}, {mean[1]:+.2f}, {mean[2]:+.2f} "
              f"| {mean[3]:+.4f}, {mean[4]:+.4f}, {mean[5]:+.4f} "
              f"| {rms([e[8] for e in rows]):.4f} | {sum(e[9] for e in rows) / len(rows):.0f} |")
    print(f"| Cramér–Rao bound, area-centroid model, at the edge-ellipse noise | {crb_rot:.2f} "
          f"| {crb_tr:.4f} | | | | | | |")
    print(f"| Cramér–Rao bound, projected-centre model (unbiased centres), same noise "
          f"| {rms([c[0] for c in crb]):.2f} | {rms([c[1] for c in crb]):.4f} | | | | | | |")
    print(f"| Cramér–Rao bound at the grey-moment noise | {crb_rot * sig_g / sig_e:.2f} "
          f"| {crb_tr * sig_g / sig_e:.4f} | | | | | | |")
    print(f"\nA mean error beyond ~2 RMS/√{n} = {2 / math.sqrt(n):.2f} × RMS is a bias.")


if __name__ == "__main__":
    main(sys.argv[1:])
