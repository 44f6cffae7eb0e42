#!/usr/bin/python3
"""Writes the seed corpora in fuzz/corpus/<target>/: small trims of the real files in ../shared
(when present) and hand-made edge cases (empty, truncated at every section boundary, counts and
shapes that overflow, NaN/inf, headers that claim terabytes). Deterministic; rerun after editing.
No numpy: the formats are written byte by byte so the edge cases stay exact."""
import gzip
import json
import os
import struct
import sys

ROOT = os.path.dirname(os.path.abspath(__file__))
SHARED = os.environ.get("T2M_SHARED_DIR", os.path.join(ROOT, "..", "..", "shared"))
SEP = b"\n--8<--\n"


def out(target, name, data):
    d = os.path.join(ROOT, "corpus", target)
    os.makedirs(d, exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(d, name), "wb") as f:
        f.write(data)


def shared(rel):
    p = os.path.join(SHARED, rel)
    return p if os.path.exists(p) else None


# ---------------------------------------------------------------- .npy
def npy(descr, shape, payload=b"", version=1, fortran=False, raw_header=None, pad_to=64):
    shape_text = "(" + ", ".join(str(d) for d in shape) + ("," if len(shape) == 1 else "") + ")"
    h = raw_header if raw_header is not None else \
        "{'descr': '%s', 'fortran_order': %s, 'shape': %s, }" % (descr, "True" if fortran else "False", shape_text)
    h = h.encode()
    prefix = 10 if version == 1 else 12
    total = prefix + len(h) + 1
    h += b" " * ((-total) % pad_to) + b"\n"
    lenb = struct.pack("<H", len(h)) if version == 1 else struct.pack("<I", len(h))
    return b"\x93NUMPY" + bytes([version, 0]) + lenb + h + payload


def f4(values):
    return struct.pack("<%df" % len(values), *values)


def f8(values):
    return struct.pack("<%dd" % len(values), *values)


def npy_seeds():
    t = "npy"
    real = shared("data/humanml3d/new_joint_vecs/012314.npy")
    if real:  # first 3 frames of a real f4 feature file, header rewritten for the new shape
        b = open(real, "rb").read()
        hl = struct.unpack("<H", b[8:10])[0]
        data = b[10 + hl:10 + hl + 3 * 263 * 4]
        out(t, "real_features_f4_3x263.npy", npy("<f4", (3, 263), data))
    real = shared("data/humanml3d/new_joints/000000.npy")
    if real:
        b = open(real, "rb").read()
        hl = struct.unpack("<H", b[8:10])[0]
        descr = "<f8" if b"<f8" in b[:10 + hl] else "<f4"
        item = 8 if descr == "<f8" else 4
        data = b[10 + hl:10 + hl + 2 * 22 * 3 * item]
        out(t, "real_joints_2x22x3.npy", npy(descr, (2, 22, 3), data))
    real = shared("data/humanml3d/Mean.npy")
    if real and os.path.getsize(real) < 4096:
        out(t, "real_mean.npy", open(real, "rb").read())
    good = npy("<f4", (2, 22, 3), f4([0.1 * i for i in range(132)]))
    out(t, "joints_2x22x3.npy", good)
    out(t, "features_f8_2x263.npy", npy("<f8", (2, 263), f8([0.0] * 526)))
    out(t, "kit_joints_1x21x3.npy", npy("<f4", (1, 21, 3), f4([0.0] * 63)))
    out(t, "v2.npy", npy("<f4", (2, 3), f4([1, 2, 3, 4, 5, 6]), version=2))
    out(t, "v3.npy", npy("<f4", (2,), f4([1, 2]), version=3))
    out(t, "scalar.npy", npy("<f8", (), f8([3.5])))
    out(t, "zero_frames.npy", npy("<f4", (0, 263)))
    out(t, "empty.npy", b"")
    # Truncated at every section boundary of `good`.
    hl = struct.unpack("<H", good[8:10])[0]
    for name, cut in [("magic", 3), ("version", 7), ("header_len", 9), ("mid_header", 40),
                      ("header_end", 10 + hl), ("mid_data", 10 + hl + 17), ("last_byte", len(good) - 1)]:
        out(t, "truncated_" + name + ".npy", good[:cut])
    out(t, "trailing_bytes.npy", good + b"\0\0\0\0")
    out(t, "terabytes.npy", npy("<f4", (1000000, 1000000, 3)))
    out(t, "shape_overflow.npy", npy("<f8", (18446744073709551615, 2)))
    out(t, "shape_digits_overflow.npy", npy("<f4", (), raw_header="{'descr': '<f4', 'fortran_order': False, "
                                            "'shape': (99999999999999999999999,), }"))
    out(t, "shape_product_overflow.npy", npy("<f4", (4294967296, 4294967296, 0)))
    out(t, "nan_inf.npy", npy("<f4", (2, 263), f4([float("nan")] + [0.0] * 262 + [float("inf")] * 263)))
    out(t, "fortran.npy", npy("<f4", (2, 3), f4([0] * 6), fortran=True))
    out(t, "big_endian.npy", npy(">f4", (2, 3), f4([0] * 6)))
    out(t, "int64.npy", npy("<i8", (2,), b"\0" * 16))
    out(t, "header_len_huge_v2.npy", b"\x93NUMPY\x02\x00\xff\xff\xff\xff{'descr'")
    out(t, "bad_version.npy", b"\x93NUMPY\x04\x00\x10\x00" + b"{}" + b" " * 13 + b"\n")
    out(t, "missing_keys.npy", npy("", (), raw_header="{'descr': '<f4', }"))
    out(t, "unknown_key.npy", npy("", (), raw_header="{'descr': '<f4', 'fortran_order': False, 'shape': (1,), 'x': 1}"))
    out(t, "no_newline.npy", b"\x93NUMPY\x01\x00\x04\x00{}  ")


# ---------------------------------------------------------------- BVH
SMALL_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Spine
  {
    OFFSET 0 10 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.0333333
0 90 0 0 0 0 10 0 0
1 90 0 5 0 0 20 0 0
"""


def trim_bvh(text, frames):
    head, motion = text.split("MOTION", 1)
    lines = motion.strip().splitlines()
    frame_lines = [l for l in lines[2:] if l.strip()][:frames]
    return head + "MOTION\nFrames: %d\nFrame Time: %s\n" % (frames, lines[1].split(":")[1].strip()) + \
        "\n".join(frame_lines) + "\n"


def bvh_seeds():
    t = "bvh"
    out(t, "small.bvh", SMALL_BVH)
    for p, name in [("/usr/share/assimp/models/BVH/01_01.bvh", "cmu_01_01_3frames.bvh")]:
        if os.path.exists(p):
            out(t, name, trim_bvh(open(p).read(), 3))
    bandai = shared("data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz")
    if bandai:
        out(t, "bandai_walk_2frames.bvh", trim_bvh(gzip.open(bandai, "rt").read(), 2))
    s = SMALL_BVH
    for name, cut in [("hierarchy", s.index("ROOT")), ("root_name", s.index("{")), ("offset", s.index("CHANNELS")),
                      ("channels", s.index("JOINT")), ("end_site", s.index("End Site") + 4),
                      ("motion", s.index("MOTION") + 6), ("frames", s.index("Frame Time")),
                      ("frame_time", s.index("0.0333333")), ("first_frame", s.index("1 90"))]:
        out(t, "truncated_" + name + ".bvh", s[:cut])
    out(t, "empty.bvh", "")
    out(t, "frames_int_max.bvh", s.replace("Frames: 2", "Frames: 2147483647"))
    out(t, "frames_huge.bvh", s.replace("Frames: 2", "Frames: 99999999999999999999"))
    out(t, "frames_negative.bvh", s.replace("Frames: 2", "Frames: -1"))
    out(t, "frames_zero.bvh", s.replace("Frames: 2\n", "Frames: 0\n").split("0 90")[0])
    out(t, "frame_time_zero.bvh", s.replace("0.0333333", "0"))
    out(t, "frame_time_nan.bvh", s.replace("0.0333333", "nan"))
    out(t, "frame_time_inf.bvh", s.replace("0.0333333", "inf"))
    out(t, "frame_time_huge.bvh", s.replace("0.0333333", "1e300"))
    out(t, "frame_time_tiny.bvh", s.replace("0.0333333", "1e-300"))
    out(t, "value_nan.bvh", s.replace("1 90 0 5", "1 nan 0 5"))
    out(t, "value_huge.bvh", s.replace("1 90 0 5", "1 1e308 0 5"))
    out(t, "channels_7.bvh", s.replace("CHANNELS 3", "CHANNELS 7"))
    out(t, "channels_huge.bvh", s.replace("CHANNELS 3", "CHANNELS 99999999999"))
    out(t, "too_few_values.bvh", s.replace("1 90 0 5 0 0 20 0 0", "1 90 0"))
    out(t, "deep.bvh", "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n" +
        "JOINT b\n{\nOFFSET 0 1 0\n" * 300 + "}\n" * 301 + "MOTION\nFrames: 1\nFrame Time: 0.1\n0\n")
    out(t, "crlf_bom.bvh", "\ufeff" + s.replace("\n", "\r\n"))


def bvh_gzip_seeds():
    t = "bvh_gzip"
    out(t, "mode0_small.bin", b"\0" + SMALL_BVH.encode())
    out(t, "mode1_truncated_half.bin", b"\x01\x80" + SMALL_BVH.encode())
    out(t, "mode2_gzip.bin", b"\x02" + gzip.compress(SMALL_BVH.encode(), mtime=0))
    g = gzip.compress(SMALL_BVH.encode(), mtime=0)
    out(t, "mode2_gzip_trailing_garbage.bin", b"\x02" + g + b"garbage")
    out(t, "mode2_two_members.bin", b"\x02" + g + g)
    out(t, "mode2_bad_crc.bin", b"\x02" + g[:-8] + b"\0\0\0\0" + g[-4:])
    out(t, "mode2_magic_only.bin", b"\x02\x1f\x8b")
    # Gzip bombs: mode 3 pads the text with 24 MiB of spaces in the harness (refused by the cap);
    # 2 MiB of padding at ~1000:1 stays under the cap's 16 MiB floor and reads.
    out(t, "mode3_bomb_24mib.bin", b"\x03" + SMALL_BVH.encode())
    out(t, "mode2_ratio_1000_under_floor.bin",
        b"\x02" + gzip.compress(SMALL_BVH.encode() + b" " * (2 << 20), compresslevel=9, mtime=0))
    bandai = shared("data/bandai-namco/dataset-1/data/dataset-1_walk_normal_001.bvh.gz")
    if bandai:
        out(t, "mode0_bandai_2frames.bin", b"\0" + trim_bvh(gzip.open(bandai, "rt").read(), 2).encode())


# ---------------------------------------------------------------- safetensors
def st(header, data=b"", length=None):
    h = json.dumps(header, separators=(",", ":")).encode() if not isinstance(header, bytes) else header
    return struct.pack("<Q", len(h) if length is None else length) + h + data


def safetensors_seeds():
    t = "safetensors"
    real = shared("reference/fixtures/official_modules/cases.safetensors")
    if real:  # the real header's metadata and its ten smallest tensors, repacked
        b = open(real, "rb").read()
        n = struct.unpack("<Q", b[:8])[0]
        h = json.loads(b[8:8 + n])
        base = 8 + n
        tensors = sorted(((k, v) for k, v in h.items() if k != "__metadata__"),
                         key=lambda kv: kv[1]["data_offsets"][1] - kv[1]["data_offsets"][0])[:10]
        header, data = {"__metadata__": h.get("__metadata__", {})}, b""
        for k, v in tensors:
            a, e = v["data_offsets"]
            header[k] = {"dtype": v["dtype"], "shape": v["shape"], "data_offsets": [len(data), len(data) + e - a]}
            data += b[base + a:base + e]
        out(t, "real_cases_small.safetensors", st(header, data))
    hdr = {"__metadata__": {"format": "pt"},
           "a": {"dtype": "F32", "shape": [2, 2], "data_offsets": [0, 16]},
           "b": {"dtype": "F16", "shape": [2], "data_offsets": [16, 20]},
           "c": {"dtype": "I64", "shape": [1], "data_offsets": [20, 28]},
           "d": {"dtype": "BOOL", "shape": [2], "data_offsets": [28, 30]},
           "e": {"dtype": "BF16", "shape": [], "data_offsets": [30, 32]}}
    data = f4([1, float("nan"), float("inf"), -0.0]) + b"\x00\x3c\x00\x7c" + struct.pack("<q", -5) + b"\x01\x00" + b"\x80\x3f"
    good = st(hdr, data)
    out(t, "all_dtypes.safetensors", good)
    out(t, "empty.safetensors", b"")
    out(t, "length_only.safetensors", good[:8])
    out(t, "truncated_header.safetensors", good[:30])
    out(t, "truncated_data.safetensors", good[:-5])
    out(t, "header_terabytes.safetensors", struct.pack("<Q", 1 << 40) + b"{}")
    out(t, "header_len_max.safetensors", struct.pack("<Q", (1 << 64) - 1) + b"{}")
    out(t, "header_past_end.safetensors", st({}, length=1000))
    out(t, "empty_object.safetensors", st({}))
    out(t, "offsets_outside.safetensors", st({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 1 << 40]}}, b"\0" * 4))
    out(t, "offsets_reversed.safetensors", st({"a": {"dtype": "F32", "shape": [0], "data_offsets": [4, 0]}}, b"\0" * 4))
    out(t, "overlap.safetensors", st({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]},
                                      "b": {"dtype": "F32", "shape": [2], "data_offsets": [4, 12]}}, b"\0" * 12))
    out(t, "gap.safetensors", st({"a": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}}, b"\0" * 8))
    out(t, "shape_mismatch.safetensors", st({"a": {"dtype": "F32", "shape": [3], "data_offsets": [0, 8]}}, b"\0" * 8))
    out(t, "shape_overflow.safetensors",
        st({"a": {"dtype": "F64", "shape": [4294967296, 4294967296, 16], "data_offsets": [0, 0]}}))
    out(t, "shape_zero_times_huge.safetensors",
        st({"a": {"dtype": "F32", "shape": [9223372036854775807, 9223372036854775807, 0], "data_offsets": [0, 0]}}))
    out(t, "shape_negative.safetensors", st({"a": {"dtype": "F32", "shape": [-1], "data_offsets": [0, 4]}}, b"\0" * 4))
    out(t, "unknown_dtype.safetensors", st({"a": {"dtype": "F8_E4M3", "shape": [1], "data_offsets": [0, 1]}}, b"\0"))
    out(t, "duplicate.safetensors", st(b'{"a":{"dtype":"U8","shape":[1],"data_offsets":[0,1]},'
                                       b'"a":{"dtype":"U8","shape":[1],"data_offsets":[0,1]}}', b"\0"))
    out(t, "metadata_not_string.safetensors", st({"__metadata__": {"x": 1}}))
    out(t, "not_object.safetensors", st(b"[1,2,3]"))
    out(t, "invalid_json.safetensors", st(b'{"a":'))


# ---------------------------------------------------------------- bundle.json
def bundle_seeds():
    t = "bundle_json"
    info = {
        "format": "t2m-bundle", "format_version": 1, "skeleton": "t2m", "feature_dim": 263, "unit_length": 4,
        "fps": 20.0, "min_sample_codes": 10, "weights_dtype": "F32",
        "components": ["generator", "length_estimator", "evaluator"],
        "network": {"dim_pose": 263, "unit_length": 4, "dim_word": 300, "dim_pos_ohot": 15, "dim_text_hidden": 512,
                    "dim_att_vec": 512, "dim_z": 128, "dim_movement_enc_hidden": 512,
                    "dim_movement_dec_hidden": 512, "dim_movement_latent": 512, "dim_pri_hidden": 1024,
                    "dim_dec_hidden": 1024, "dim_pos_hidden": 1024, "n_layers": 1, "dim_len_hidden": 512,
                    "num_classes": 50, "dim_coemb_hidden": 512, "dim_text_hidden_eval": 512,
                    "dim_motion_hidden_eval": 1024, "max_pe_len": 300},
        "vocabulary": {"size": 10, "dim": 300},
        "provenance": {"source": "official", "data": "HumanML3D", "commands": ["x"], "code_version": "v",
                       "created": "2026-12-13T08:52:27Z", "training_time_s": None},
        "metrics": [{"name": "fid", "value": 0.5, "conf95": 0.01, "split": "test", "note": ""}],
        "manifest": {n: {"sha256": "0" * 64, "bytes": 1180} for n in
                     ["mean.npy", "std.npy", "weights.safetensors", "word_vectors.npy", "words.txt"]},
    }
    out(t, "t2m.json", json.dumps(info, indent=2))
    out(t, "empty.json", "")
    out(t, "not_object.json", "[]")
    for k, v in [("format_version", 99), ("feature_dim", -1), ("feature_dim", 1 << 62), ("fps", 1e308),
                 ("unit_length", 0), ("skeleton", "horse"), ("weights_dtype", "F8"), ("components", ["x"]),
                 ("vocabulary", {"size": 1 << 40, "dim": 1 << 40}), ("min_sample_codes", -5)]:
        bad = dict(info)
        bad[k] = v
        tag = {list: "unknown", dict: "object"}.get(type(v), str(v)[:10].replace("/", "_"))
        out(t, "bad_%s_%s.json" % (k, tag), json.dumps(bad))
    bad = dict(info)
    bad["network"] = dict(info["network"], dim_pose=2147483648, n_layers=-1)
    out(t, "bad_network.json", json.dumps(bad))
    bad = dict(info)
    bad["manifest"] = {"../../etc/passwd": {"sha256": "z", "bytes": -1}}
    out(t, "bad_manifest.json", json.dumps(bad))
    out(t, "truncated.json", json.dumps(info)[:200])
    out(t, "nan.json", json.dumps(info).replace("0.5", "NaN"))


# ---------------------------------------------------------------- text
def text_seeds():
    real = shared("data/humanml3d/texts/000000.txt")
    if real:
        out("text_line", "real_000000.txt", open(real, "rb").read())
    t = "text_line"
    out(t, "one.txt", "a man walks forward.#a/DET man/NOUN walk/VERB forward/ADV#0.0#0.0\n")
    out(t, "timed.txt", "a man jumps.#a/DET man/NOUN jump/VERB#1.5#3.25\r\n")
    out(t, "nan_times.txt", "a man jumps.#a/DET man/NOUN jump/VERB#nan#inf\n")
    out(t, "huge_times.txt", "a man jumps.#a/DET man/NOUN jump/VERB#1e999#-1e999\n")
    out(t, "three_fields.txt", "a man#a/DET man/NOUN#0.0\n")
    out(t, "five_fields.txt", "a#b/DET#0#0#0\n")
    out(t, "bad_token.txt", "a man#a/DET manNOUN#0#0\n")
    out(t, "empty_caption.txt", "#a/DET#0#0\n")
    out(t, "empty.txt", "")
    out(t, "blank_lines.txt", "\n\r\n\n")
    t = "prompt_file"
    out(t, "momask.txt", "a person walks forward and then turns left.#120\n"
                         "a man jumps on the spot.#NA\nsomeone waves with the right hand#na\n")
    out(t, "seconds.txt", "a person runs#3.2s\r\na person sits down# 4.5 S \n")
    out(t, "hash_in_text.txt", "a #1 fan cheers#40\n##\n")
    out(t, "no_length.txt", "a person walks\nempty length#\n\n   \t\n")
    out(t, "empty.txt", "")
    out(t, "blank_lines.txt", "\n \t\n\r\n")
    out(t, "no_text.txt", "#64\n")
    out(t, "bad_lengths.txt", "a#forty\nb#12.5\nc#inf\nd#nan\ne#1e999\nf#-0x1p3\ng#s\n")
    out(t, "huge_length.txt", "a person walks#" + "9" * 400 + "\n")
    out(t, "no_newline.txt", "a person walks#64")
    out(t, "utf8_nul.txt", b"Ein Mensch ge\xc3\xa4ht\0#\xff12\n\xed\xa0\x80#8\n")
    t = "tokenizer"
    for i, c in enumerate(["a man walks forward and then turns left.", "A person's left hand waves, then they can't stop!",
                           "someone jumps 10m up-and-down...", "the figure swings its arms in a counterclockwise circle",
                           "Человек идёт вперёд", "ένας άνθρωπος περπατά", "café naïve résumé", "😀 walks 😀",
                           "", "   ", "!!!", "12345", "a\tb\nc", "x" * 300]):
        out(t, "caption_%02d.txt" % i, c)
    out(t, "invalid_utf8.txt", b"a man \xff walks")
    out(t, "overlong.txt", b"a \xc0\xaf b")
    out(t, "surrogate.txt", b"a \xed\xa0\x80 b")
    out(t, "truncated_utf8.txt", b"walks \xe2\x82")
    out(t, "nul.txt", b"a\0man")
    t = "glove"
    out(t, "glove.txt", "the 0.1 0.2 0.3\nman -1 0 1e-3\nwalk 1 2 3\n")
    out(t, "fasttext.vec", "2 3\nthe 0.1 0.2 0.3\nman -1 0 1\n")
    out(t, "header_count_wrong.vec", "5 3\nthe 0.1 0.2 0.3\n")
    out(t, "header_huge.vec", "18446744073709551615 18446744073709551615\nthe 0.1\n")
    out(t, "dim_mismatch.txt", "the 0.1 0.2 0.3\nman 1 2\n")
    out(t, "nan.txt", "the nan 0.2\n")
    out(t, "inf.txt", "the 1e39 0.2\n")
    out(t, "duplicate.txt", "the 1\nthe 2\n")
    out(t, "empty.txt", "")
    out(t, "crlf.txt", "the 1 2\r\nman 3 4\r\n")
    out(t, "vocab_pair.bin", b"the\nman\nwalk" + SEP + npy("<f4", (3, 2), f4([1, 2, 3, 4, 5, 6])))
    out(t, "vocab_pair_mismatch.bin", b"the\nman" + SEP + npy("<f8", (3, 2), f8([1, 2, 3, 4, 5, 6])))
    out(t, "vocab_pair_terabytes.bin", b"the" + SEP + npy("<f4", (1, 1 << 40)))
    words = shared("data/t2m-vocab/words.txt")
    if words:
        w = open(words, "rb").read().split(b"\n")[:20]
        out(t, "vocab_pair_real_words.bin", b"\n".join(w) + SEP + npy("<f4", (len(w), 2), f4([0.5] * 2 * len(w))))


# ---------------------------------------------------------------- dataset labels
def label_seeds():
    d1 = shared("data/bandai-namco/dataset-1")
    t = "label_json"
    if d1:
        for name in ["dataset-1_walk_normal_001.json", "dataset-1_bow_angry_001.json"]:
            p = os.path.join(d1, "data", name)
            if os.path.exists(p):
                out(t, "real_" + name, open(p, "rb").read())
    out(t, "ok.json", '{"content": 0, "style": 1}')
    for name, text in [("empty", ""), ("negative", '{"content": -1, "style": 0}'), ("float", '{"content": 0.5, "style": 0}'),
                       ("huge", '{"content": 18446744073709551616, "style": 0}'), ("string", '{"content": "walk", "style": 0}'),
                       ("missing", '{"content": 0}'), ("array", "[0, 1]"), ("truncated", '{"content": 0, "sty'),
                       ("nested", '{"content": {"a": [[[[[[]]]]]]}, "style": 0}'), ("extra", '{"content": 0, "style": 0, "x": null}'),
                       ("name", "dataset-1_walk-left_happy_001")]:
        out(t, name + ".json", text)
    t = "label_cfg"
    if d1:
        c = open(os.path.join(d1, "cfg/content_label.txt"), "rb").read()
        s = open(os.path.join(d1, "cfg/style_label.txt"), "rb").read()
        out(t, "real_dataset1.txt", c + SEP + s)
    out(t, "small.txt", b"dataset-1_walk\ndataset-1_run\n" + SEP + b"dataset-1_normal\n")
    out(t, "mixed_prefix.txt", b"dataset-1_walk\ndataset-2_run\n" + SEP + b"dataset-1_normal\n")
    out(t, "no_prefix.txt", b"walk\n" + SEP + b"normal\n")
    out(t, "empty_lists.txt", SEP)
    out(t, "crlf.txt", b"dataset-1_walk\r\n\r\n" + SEP + b"dataset-1_normal\r\n")
    out(t, "duplicates.txt", b"dataset-1_walk\ndataset-1_walk\n" + SEP + b"dataset-1_normal\n")
    out(t, "underscore_label.txt", b"dataset-1_\ndataset-1__\n" + SEP + b"_\n")
    t = "label_table"
    out(t, "table.csv", "file,caption,start,end\nclip.bvh,a person walks forward,0,2.5\nclip.bvh,\"he says \"\"hi\"\"\",,\n")
    out(t, "no_header.csv", "a.bvh,someone runs\nb.bvh.gz,someone jumps,1,0\n")
    out(t, "unterminated.csv", "a.bvh,\"someone runs\n")
    out(t, "nan_times.csv", "a.bvh,x,nan,inf\n")
    out(t, "huge_times.csv", "a.bvh,x,1e999,-1e999\n")
    out(t, "absolute.csv", "/nonexistent/a.bvh,x\n../../etc/passwd,y\n")
    out(t, "too_many.csv", "a,b,c,d,e,f\n")
    out(t, "empty.csv", "")
    out(t, "empty_fields.csv", ",,,\n")


if __name__ == "__main__":
    npy_seeds()
    bvh_seeds()
    bvh_gzip_seeds()
    safetensors_seeds()
    bundle_seeds()
    text_seeds()
    label_seeds()
    total = 0
    for dp, _, fs in os.walk(os.path.join(ROOT, "corpus")):
        total += sum(os.path.getsize(os.path.join(dp, f)) for f in fs)
    print("corpus bytes:", total, file=sys.stderr)
