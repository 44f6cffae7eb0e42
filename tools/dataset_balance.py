#!/usr/bin/env python3
"""What the generator of the bundled model sees of each action, from a built dataset.

    tools/dataset_balance.py DATASET [--split train] [--config assets_spec/train_budget_2h.json]

Reads DATASET/index.csv, <split>.txt, texts/ and the frame counts of new_joint_vecs/*.npy (the .npy
header only; no numpy needed), and prints markdown tables:
  1. per action and side (mirrors counted on the side they show: a mirrored left-hand wave is a
     right-hand wave with "right" captions): clips, captions, distinct captions, frame quantiles;
  2. whether the mirrors' captions name the side their motion shows (left/right swapped);
  3. the expected number of times a clip of each action reaches the generator under the recipe
     (t2m train: the curriculum from schedule_start codes, up to max_sub_epochs passes of at most
     max_batches batches per length, a pass drawing its batches from a shuffle of the items at least
     4 * length frames long, until fewer than one batch of items is left; then bucket_epochs epochs
     of max_batches batches drawn from all items). Every pass of the actual run went its full
     max_sub_epochs (the manifest: 140 passes over 35 lengths), so no early stop is modelled.
"""
import argparse
import ast
import collections
import csv
import json
import os
import re
import statistics
import sys

SIDES = {"left": "right", "right": "left"}


def npy_frames(path):
    with open(path, "rb") as f:
        head = f.read(10)
        if head[:6] != b"\x93NUMPY":
            raise SystemExit(f"{path}: not a .npy file")
        major = head[6]
        hlen = int.from_bytes(head[8:10], "little") if major == 1 else int.from_bytes(head[8:12], "little")
        if major != 1:
            f.seek(12)
        else:
            f.seek(10)
        header = ast.literal_eval(f.read(hlen).decode("latin1"))
    return header["shape"][0]


def action_of(described, mirrored):
    """The action a motion shows: the measured label, its side swapped for a mirror."""
    if not mirrored:
        return described
    return re.sub(r"\b(left|right)\b", lambda m: SIDES[m.group(1)], described.replace("-", " ")).replace(" ", "-")


def quantiles(xs):
    xs = sorted(xs)
    q = lambda p: xs[min(len(xs) - 1, int(p * (len(xs) - 1) + 0.5))]
    return q(0.0), q(0.25), q(0.5), q(0.75), q(1.0)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dataset")
    ap.add_argument("--split", default="train")
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    ap.add_argument("--config", default=os.path.join(here, "assets_spec", "train_budget_2h.json"))
    a = ap.parse_args()

    cfg = json.load(open(a.config))
    g = cfg.get("generator", {})
    start = g.get("schedule_start", 10)
    end = g.get("schedule_end", 49)
    passes = g.get("max_sub_epochs", 50)
    max_batches = g.get("max_batches", 1 << 30)
    bucket_epochs = g.get("bucket_epochs", 0)
    batch = g.get("batch_size", 32)
    balance = g.get("bucket_balance", 0.0)
    max_repeat = g.get("bucket_max_repeat", 4)

    index = {}
    with open(os.path.join(a.dataset, "index.csv")) as f:
        for row in csv.DictReader(f):
            index[row["id"]] = row
    ids = [l.strip() for l in open(os.path.join(a.dataset, a.split + ".txt")) if l.strip()]

    clips = []  # (id, action, frames, captions)
    for i in ids:
        mirrored = i.startswith("M")
        row = index[i[1:] if mirrored else i]
        frames = npy_frames(os.path.join(a.dataset, "new_joint_vecs", i + ".npy"))
        caps = [l.split("#")[0] for l in open(os.path.join(a.dataset, "texts", i + ".txt")) if l.strip()]
        clips.append((i, action_of(row["described_as"], mirrored), frames, caps, mirrored))
    # Items of the loader: 40 <= frames < 200 (model/train_data.h).
    items = [c for c in clips if 40 <= c[2] < 200]

    # Expected exposures of each item.
    exposure = collections.defaultdict(float)
    frames_seen = collections.defaultdict(float)
    total_batches = 0
    total_passes = 0
    length = start
    while length <= end:
        ml = 4 * length
        pool = [c for c in items if c[2] >= ml]
        nb = min(max_batches, len(pool) // batch)
        if nb == 0:
            break
        p = nb * batch / len(pool)
        for c in pool:
            exposure[c[0]] += passes * p
            frames_seen[c[0]] += passes * p * ml
        total_batches += passes * nb
        total_passes += passes
        length += 1
    last_length = length - 1
    bucket_exposure = collections.defaultdict(float)
    # bucket_balance (train_data.h content_balance_repeats): an action of n items repeated
    # round(min(bucket_max_repeat, (n_max / n)^balance)) times in each bucketed epoch.
    per_action = collections.Counter(c[1] for c in items)
    most = max(per_action.values())
    repeats = {c[0]: (int(min(float(max_repeat), (most / per_action[c[1]]) ** balance) + 0.5) if balance > 0 else 1) for c in items}
    if bucket_epochs:
        pool = sum(repeats.values())
        nb = min(max_batches, pool // batch)
        p = nb * batch / pool
        for c in items:
            bucket_exposure[c[0]] += bucket_epochs * p * repeats[c[0]]
            frames_seen[c[0]] += bucket_epochs * p * min(4 * (c[2] // 4), 4 * end)  # about its own length

    by = collections.defaultdict(list)
    for c in clips:
        by[c[1]].append(c)

    print(f"## {a.split} split of {a.dataset}: {len(clips)} clips ({len(items)} loader items), "
          f"{sum(len(c[3]) for c in clips)} captions\n")
    print("| action shown | clips (mirrors) | share | captions | distinct | frames min/q1/median/q3/max | "
          "curriculum draws per clip | bucketed draws per clip | all draws per clip | share of all draws | "
          "frames seen per clip |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    all_draws = sum(exposure.values()) + sum(bucket_exposure.values())
    for act in sorted(by, key=lambda k: -len(by[k])):
        cs = by[act]
        caps = [x for c in cs for x in c[3]]
        cur = statistics.mean(exposure[c[0]] for c in cs)
        buc = statistics.mean(bucket_exposure[c[0]] for c in cs)
        share = sum(exposure[c[0]] + bucket_exposure[c[0]] for c in cs) / all_draws
        fs = statistics.mean(frames_seen[c[0]] for c in cs)
        q = "/".join(str(x) for x in quantiles([c[2] for c in cs]))
        print(f"| {act} | {len(cs)} ({sum(c[4] for c in cs)}) | {100 * len(cs) / len(clips):.1f} % | {len(caps)} | "
              f"{len(set(caps))} | {q} | {cur:.2f} | {buc:.2f} | {cur + buc:.2f} | {100 * share:.1f} % | {fs:.0f} |")
    print(f"\ncurriculum {start} -> {last_length} codes, {total_passes} passes, {total_batches} batches of {batch}; "
          f"bucketed {bucket_epochs} epochs of {min(max_batches, len(items) // batch)} batches\n")

    # Mirror captions: does a caption name the side its motion shows?
    print("| action shown | captions naming the shown side | naming the other side |")
    print("|---|---|---|")
    for act in sorted(by):
        m = re.search(r"\b(left|right)\b", act.replace("-", " "))
        if not m:
            continue
        side, other = m.group(1), SIDES[m.group(1)]
        caps = [x for c in by[act] for x in c[3]]
        good = sum(bool(re.search(rf"\b{side}\b", x)) for x in caps)
        bad = sum(bool(re.search(rf"\b{other}\b", x)) for x in caps)
        print(f"| {act} | {good} of {len(caps)} | {bad} |")


if __name__ == "__main__":
    sys.exit(main())
