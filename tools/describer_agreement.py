#!/usr/bin/env python3
"""How often `t2m motion describe` gives the real clips of each action the label the sentence check expects.

    t2m motion describe --json DATASET/new_joints/*.npy > describe.jsonl
    tools/describer_agreement.py DATASET describe.jsonl [--split train|val|test|all]

Mirrors are counted on the side they show (a mirrored left-hand wave is a right-hand wave). Prints a
markdown table: per action the clips, the fraction labelled as expected, the other labels, and the
median of the descriptors that decide the label (travel, direction, wrist swings).
"""
import argparse
import collections
import csv
import json
import math
import os
import re
import statistics

SIDES = {"left": "right", "right": "left"}
# The dataset's content label (as described from the motion) -> the describer's label.
EXPECTED = {
    "walk": "walk", "run": "run", "dash": "run", "walk-back": "walk-back",
    "walk-left": "walk-left", "walk-right": "walk-right",
    "walk-turn-left": "turn-left", "walk-turn-right": "turn-right",
    "wave-left-hand": "wave-left", "wave-right-hand": "wave-right", "wave-both-hands": "wave-both",
    "raise-up-left-hand": "raise-left", "raise-up-right-hand": "raise-right", "raise-up-both-hands": "raise-both",
}


def swap(s):
    return re.sub(r"\b(left|right)\b", lambda m: SIDES[m.group(1)], s.replace("-", " ")).replace(" ", "-")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("describe")
    ap.add_argument("--split", default="all")
    a = ap.parse_args()
    index = {}
    with open(os.path.join(a.dataset, "index.csv")) as f:
        for row in csv.DictReader(f):
            index[row["id"]] = row
    rows = collections.defaultdict(list)
    for line in open(a.describe):
        d = json.loads(line)
        i = os.path.splitext(os.path.basename(d["file"]))[0]
        mirrored = i.startswith("M")
        row = index[i[1:] if mirrored else i]
        if a.split != "all" and row["split"] != a.split:
            continue
        act = swap(row["described_as"]) if mirrored else row["described_as"]
        rows[act].append(d)
    print("| action (real clips) | clips | labelled as expected | other labels | median travel m | "
          "median direction deg | median swings L/R | median cadence spm |")
    print("|---|---|---|---|---|---|---|---|")
    for act in sorted(rows, key=lambda k: -len(rows[k])):
        ds = rows[act]
        exp = EXPECTED.get(act, "stand")
        c = collections.Counter(d["label"] for d in ds)
        others = ", ".join(f"{k} {v}" for k, v in c.most_common() if k != exp)
        travel = statistics.median(math.hypot(d["forward_m"], d["left_m"]) for d in ds)
        direction = statistics.median(math.degrees(math.atan2(d["left_m"], d["forward_m"])) for d in ds)
        sl = statistics.median(d["left_wrist"]["lateral_swings"] for d in ds)
        sr = statistics.median(d["right_wrist"]["lateral_swings"] for d in ds)
        cad = statistics.median(d["cadence_spm"] for d in ds)
        print(f"| {act} → {exp} | {len(ds)} | {c[exp]} ({100 * c[exp] / len(ds):.0f} %) | {others or '–'} | "
              f"{travel:.2f} | {direction:.0f} | {sl:g}/{sr:g} | {cad:.0f} |")


if __name__ == "__main__":
    main()
