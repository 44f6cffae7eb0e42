#!/usr/bin/python3
"""Test of tools/convert_official.py: writes checkpoints in the official layout (the official module
structure re-declared with torch.nn, the official dict keys and optimizer states, torch.save in both the
zip and the legacy format, the glove pickles), converts them and checks the bundle: every tensor equals the
original, the statistics and vocabulary round-trip, the manifest hashes match, hostile or broken inputs are
refused with a message naming the file. With a t2m executable as the first argument, `t2m bundle check`
must accept the result too.

Usage: convert_official_test.py [T2M_EXECUTABLE]. Exit 77 (skipped) without numpy/torch.
"""

import hashlib
import io
import json
import os
import pickle
import subprocess
import sys
import tempfile

try:
    import numpy as np
    import torch
    import torch.nn as nn
except ImportError as e:  # python3-torch is optional (scripts/setup.sh T2M_WITH_PYTHON)
    print(f"skipped: {e}")
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "tools"))
import convert_official as conv  # noqa: E402  (needs only numpy; torch here writes the official files)

# The sizes of the official-modules fixture: small and all distinct, so a swapped dimension shows.
CFG = dict(dim_pose=263, dim_word=300, dim_pos_ohot=15, dim_text_hidden=16, dim_att_vec=12, dim_z=8,
           dim_movement_enc_hidden=24, dim_movement_dec_hidden=22, dim_movement_latent=20, dim_pri_hidden=26,
           dim_dec_hidden=28, dim_pos_hidden=30, n_layers=1, dim_len_hidden=18, num_classes=50,
           dim_coemb_hidden=12, dim_text_hidden_eval=14, dim_motion_hidden_eval=10)


# --- the official module structure (networks/modules.py), names and layer order only ----------------

class PositionalEncoding(nn.Module):
    def __init__(self, d_model, max_len=300):
        super().__init__()
        pe = torch.zeros(max_len, d_model)
        position = torch.arange(0, max_len).unsqueeze(1).float()
        div = torch.exp(torch.arange(0, d_model, 2).float() * -(np.log(10000.0) / d_model))
        pe[:, 0::2] = torch.sin(position * div)
        pe[:, 1::2] = torch.cos(position * div)
        self.register_buffer("pe", pe)


class MovementConvEncoder(nn.Module):
    def __init__(self, i, h, o):
        super().__init__()
        self.main = nn.Sequential(nn.Conv1d(i, h, 4, 2, 1), nn.Dropout(0.2), nn.LeakyReLU(0.2, inplace=True),
                                  nn.Conv1d(h, o, 4, 2, 1), nn.Dropout(0.2), nn.LeakyReLU(0.2, inplace=True))
        self.out_net = nn.Linear(o, o)


class MovementConvDecoder(nn.Module):
    def __init__(self, i, h, o):
        super().__init__()
        self.main = nn.Sequential(nn.ConvTranspose1d(i, h, 4, 2, 1), nn.LeakyReLU(0.2, inplace=True),
                                  nn.ConvTranspose1d(h, o, 4, 2, 1), nn.LeakyReLU(0.2, inplace=True))
        self.out_net = nn.Linear(o, o)


class TextEncoderBiGRU(nn.Module):
    def __init__(self, word_size, pos_size, hidden_size):
        super().__init__()
        self.pos_emb = nn.Linear(pos_size, word_size)
        self.input_emb = nn.Linear(word_size, hidden_size)
        self.gru = nn.GRU(hidden_size, hidden_size, batch_first=True, bidirectional=True)
        self.hidden = nn.Parameter(torch.randn((2, 1, hidden_size), requires_grad=True))


class TextDecoder(nn.Module):
    def __init__(self, text_size, input_size, output_size, hidden_size, n_layers):
        super().__init__()
        self.emb = nn.Sequential(nn.Linear(input_size, hidden_size), nn.LayerNorm(hidden_size),
                                 nn.LeakyReLU(0.2, inplace=True))
        self.gru = nn.ModuleList([nn.GRUCell(hidden_size, hidden_size) for _ in range(n_layers)])
        self.z2init = nn.Linear(text_size, hidden_size * n_layers)
        self.positional_encoder = PositionalEncoding(hidden_size)
        self.mu_net = nn.Linear(hidden_size, output_size)
        self.logvar_net = nn.Linear(hidden_size, output_size)


class TextVAEDecoder(nn.Module):
    def __init__(self, text_size, input_size, output_size, hidden_size, n_layers):
        super().__init__()
        self.emb = nn.Sequential(nn.Linear(input_size, hidden_size), nn.LayerNorm(hidden_size),
                                 nn.LeakyReLU(0.2, inplace=True))
        self.z2init = nn.Linear(text_size, hidden_size * n_layers)
        self.gru = nn.ModuleList([nn.GRUCell(hidden_size, hidden_size) for _ in range(n_layers)])
        self.positional_encoder = PositionalEncoding(hidden_size)
        self.output = nn.Sequential(nn.Linear(hidden_size, hidden_size), nn.LayerNorm(hidden_size),
                                    nn.LeakyReLU(0.2, inplace=True), nn.Linear(hidden_size, output_size))


class AttLayer(nn.Module):
    def __init__(self, query_dim, key_dim, value_dim):
        super().__init__()
        self.W_q = nn.Linear(query_dim, value_dim)
        self.W_k = nn.Linear(key_dim, value_dim, bias=False)
        self.W_v = nn.Linear(key_dim, value_dim)
        self.softmax = nn.Softmax(dim=1)


class MotionLenEstimatorBiGRU(nn.Module):
    def __init__(self, word_size, pos_size, hidden_size, output_size):
        super().__init__()
        self.pos_emb = nn.Linear(pos_size, word_size)
        self.input_emb = nn.Linear(word_size, hidden_size)
        self.gru = nn.GRU(hidden_size, hidden_size, batch_first=True, bidirectional=True)
        nd = 512
        self.output = nn.Sequential(nn.Linear(hidden_size * 2, nd), nn.LayerNorm(nd), nn.LeakyReLU(0.2, inplace=True),
                                    nn.Linear(nd, nd // 2), nn.LayerNorm(nd // 2), nn.LeakyReLU(0.2, inplace=True),
                                    nn.Linear(nd // 2, nd // 4), nn.LayerNorm(nd // 4),
                                    nn.LeakyReLU(0.2, inplace=True), nn.Linear(nd // 4, output_size))
        self.hidden = nn.Parameter(torch.randn((2, 1, hidden_size), requires_grad=True))


class TextEncoderBiGRUCo(nn.Module):
    def __init__(self, word_size, pos_size, hidden_size, output_size):
        super().__init__()
        self.pos_emb = nn.Linear(pos_size, word_size)
        self.input_emb = nn.Linear(word_size, hidden_size)
        self.gru = nn.GRU(hidden_size, hidden_size, batch_first=True, bidirectional=True)
        self.output_net = nn.Sequential(nn.Linear(hidden_size * 2, hidden_size), nn.LayerNorm(hidden_size),
                                        nn.LeakyReLU(0.2, inplace=True), nn.Linear(hidden_size, output_size))
        self.hidden = nn.Parameter(torch.randn((2, 1, hidden_size), requires_grad=True))


class MotionEncoderBiGRUCo(nn.Module):
    def __init__(self, input_size, hidden_size, output_size):
        super().__init__()
        self.input_emb = nn.Linear(input_size, hidden_size)
        self.gru = nn.GRU(hidden_size, hidden_size, batch_first=True, bidirectional=True)
        self.output_net = nn.Sequential(nn.Linear(hidden_size * 2, hidden_size), nn.LayerNorm(hidden_size),
                                        nn.LeakyReLU(0.2, inplace=True), nn.Linear(hidden_size, output_size))
        self.hidden = nn.Parameter(torch.randn((2, 1, hidden_size), requires_grad=True))


def build_modules(c):
    text_size = 2 * c["dim_text_hidden"]
    lat, att = c["dim_movement_latent"], c["dim_att_vec"]
    gen = {
        "text_enc": TextEncoderBiGRU(c["dim_word"], c["dim_pos_ohot"], c["dim_text_hidden"]),
        "seq_pri": TextDecoder(text_size, lat + att, c["dim_z"], c["dim_pri_hidden"], c["n_layers"]),
        "seq_post": TextDecoder(text_size, att + 2 * lat, c["dim_z"], c["dim_pos_hidden"], c["n_layers"]),
        "seq_dec": TextVAEDecoder(text_size, lat + c["dim_z"] + att, lat, c["dim_dec_hidden"], c["n_layers"]),
        "att_layer": AttLayer(c["dim_dec_hidden"], text_size, att),
        "mov_enc": MovementConvEncoder(c["dim_pose"] - 4, c["dim_movement_enc_hidden"], lat),
        "mov_dec": MovementConvDecoder(lat, c["dim_movement_dec_hidden"], c["dim_pose"]),
    }
    est = {"estimator": MotionLenEstimatorBiGRU(c["dim_word"], c["dim_pos_ohot"], c["dim_len_hidden"],
                                                 c["num_classes"])}
    ev = {
        "text_encoder": TextEncoderBiGRUCo(c["dim_word"], c["dim_pos_ohot"], c["dim_text_hidden_eval"],
                                           c["dim_coemb_hidden"]),
        "motion_encoder": MotionEncoderBiGRUCo(lat, c["dim_motion_hidden_eval"], c["dim_coemb_hidden"]),
        "movement_encoder": MovementConvEncoder(c["dim_pose"] - 4, c["dim_movement_enc_hidden"], lat),
    }
    return gen, est, ev


def checkpoint(modules, extra, with_optimizers):
    """The dict torch.save writes in the official trainers: state_dicts, optimizer states, counters."""
    d = {k: m.state_dict() for k, m in modules.items()}
    if with_optimizers:
        for k, m in modules.items():
            d["opt_" + k] = torch.optim.Adam(m.parameters(), lr=2e-4).state_dict()
    d.update(extra)
    return d


def write_official_tree(root, legacy_format, seed=0):
    torch.manual_seed(seed)
    gen, est, ev = build_modules(CFG)
    ck = os.path.join(root, "checkpoints", "t2m")
    glove = os.path.join(root, "glove")
    for sub in ("Comp_v6_KLD01/model", "Comp_v6_KLD01/meta", "length_est_bigru/model", "text_mot_match/model"):
        os.makedirs(os.path.join(ck, sub), exist_ok=True)
    os.makedirs(glove, exist_ok=True)
    kw = {"_use_new_zipfile_serialization": not legacy_format}
    torch.save(checkpoint(gen, {"ep": 344, "total_it": 1000, "sub_ep": 3, "sl_len": 49}, True),
               os.path.join(ck, "Comp_v6_KLD01/model/latest.tar"), **kw)
    torch.save(checkpoint(est, {"epoch": 10, "niter": 5000}, True),
               os.path.join(ck, "length_est_bigru/model/latest.tar"), **kw)
    torch.save(checkpoint(ev, {"epoch": 7, "iter": 700}, False), os.path.join(ck, "text_mot_match/model/finest.tar"),
               **kw)
    rng = np.random.default_rng(seed)
    mean = rng.normal(size=263).astype("<f4")
    std = (rng.uniform(0.1, 0.4, size=263)).astype("<f4")
    std[0:4] /= 25.0
    std[259:] /= 25.0
    np.save(os.path.join(ck, "Comp_v6_KLD01/meta/mean.npy"), mean)
    np.save(os.path.join(ck, "Comp_v6_KLD01/meta/std.npy"), std)
    with open(os.path.join(ck, "Comp_v6_KLD01/opt.txt"), "w") as f:
        f.write("------------ Options -------------\n")
        for k, v in sorted({"dataset_name": "t2m", "dim_att_vec": 12, "dim_z": 8, "dim_text_hidden": 16,
                            "lambda_kld": 0.01, "is_train": True, "name": "Comp_v6_KLD01"}.items()):
            f.write(f"{k}: {v}\n")
        f.write("-------------- End ----------------\n")
    words = ["sos", "eos", "unk", "a", "man", "kick", "walk", "forward", "left", "the"]
    with open(os.path.join(glove, "our_vab_words.pkl"), "wb") as f:
        pickle.dump(words, f)
    with open(os.path.join(glove, "our_vab_idx.pkl"), "wb") as f:
        pickle.dump({w: i for i, w in enumerate(words)}, f)
    vectors = rng.normal(size=(len(words), 300)).astype("<f8")  # dtype of the release unknown: f8 here
    np.save(os.path.join(glove, "our_vab_data.npy"), vectors)
    originals = {}
    for group in (gen, est, ev):
        for k, m in group.items():
            for n, t in m.state_dict().items():
                originals[f"{k}.{n}"] = t.numpy().copy()
    return ck, glove, originals, mean, std, words, vectors


FAILURES = []


def check(cond, what):
    print(("ok   " if cond else "FAIL ") + what)
    if not cond:
        FAILURES.append(what)


def run_convert(ck, glove, out, *extra):
    from contextlib import redirect_stderr
    err = io.StringIO()
    with redirect_stderr(err):
        rc = conv.main(["--checkpoints", ck, "--glove", glove, "--out", out, *extra])
    return rc, err.getvalue()


def verify_bundle(out, originals, mean, std, words, vectors, dtype):
    info = json.load(open(os.path.join(out, "bundle.json")))
    check(info["format_version"] == 1 and info["skeleton"] == "t2m" and info["feature_dim"] == 263,
          "bundle.json header fields")
    net = info["network"]
    check(all(net[k] == v for k, v in CFG.items()) and net["max_pe_len"] == 300 and net["unit_length"] == 4,
          f"network config inferred from the shapes ({net})")
    check(info["components"] == ["generator", "length_estimator", "evaluator"], "components")
    for name, entry in info["manifest"].items():
        data = open(os.path.join(out, name), "rb").read()
        check(hashlib.sha256(data).hexdigest() == entry["sha256"] and len(data) == entry["bytes"],
              f"manifest sha256 of {name}")
    st = conv.read_safetensors(os.path.join(out, "weights.safetensors"))
    check(set(st) == set(originals), f"tensor names equal the official keys ({len(st)} tensors)")
    exact = all(st[n].dtype == np.dtype(dtype) and st[n].shape == originals[n].shape for n in originals)
    check(exact, f"tensor dtypes {dtype} and shapes")
    if dtype == "<f4":
        check(all(np.array_equal(st[n], originals[n]) for n in originals), "tensors equal the originals exactly")
    else:
        check(all(np.array_equal(st[n], originals[n].astype("<f2")) for n in originals),
              "float16 tensors equal the originals rounded to float16")
    for probe in ("text_enc.input_emb.weight", "seq_pri.gru.0.weight_ih", "seq_dec.output.3.bias",
                  "att_layer.W_k.weight", "mov_dec.main.0.weight", "estimator.output.9.bias",
                  "text_encoder.output_net.3.weight", "motion_encoder.hidden", "movement_encoder.main.3.bias",
                  "seq_pri.positional_encoder.pe"):
        check(probe in st, f"has {probe}")
    check(np.array_equal(np.load(os.path.join(out, "mean.npy")), mean), "mean.npy round-trips")
    check(np.array_equal(np.load(os.path.join(out, "std.npy")), std), "std.npy round-trips (meta std as given)")
    check(open(os.path.join(out, "words.txt")).read().split("\n")[:-1] == words, "words.txt in vocabulary order")
    wv = np.load(os.path.join(out, "word_vectors.npy"))
    check(wv.dtype == np.dtype("<f4") and np.array_equal(wv, vectors.astype("<f4")), "word vectors as float32")
    return info


def main():
    t2m_exe = sys.argv[1] if len(sys.argv) > 1 else None
    with tempfile.TemporaryDirectory() as tmp:
        for legacy in (False, True):
            root = os.path.join(tmp, "legacy" if legacy else "zip")
            ck, glove, originals, mean, std, words, vectors = write_official_tree(root, legacy)
            out = os.path.join(root, "bundle")
            rc, err = run_convert(ck, glove, out)
            check(rc == 0, f"convert ({'legacy' if legacy else 'zip'} format) succeeds {err}")
            if rc == 0:
                verify_bundle(out, originals, mean, std, words, vectors, "<f4")
                check(not any(n.startswith(".bundle.") for n in os.listdir(root)), "no temporary folder left")
                if t2m_exe:
                    p = subprocess.run([t2m_exe, "bundle", "check", out], capture_output=True, text=True)
                    check(p.returncode == 0, f"t2m bundle check accepts the bundle: {p.stdout}{p.stderr}")

        root = os.path.join(tmp, "zip")
        ck, glove = os.path.join(root, "checkpoints", "t2m"), os.path.join(root, "glove")
        # Converting again over an existing bundle replaces it; float16 storage.
        out = os.path.join(root, "bundle")
        rc, err = run_convert(ck, glove, out, "--dtype", "float16")
        check(rc == 0, "convert with --dtype float16 over an existing bundle " + err)
        _, _, originals, mean, std, words, vectors = write_official_tree(os.path.join(tmp, "again"), False)
        if rc == 0:
            verify_bundle(out, originals, mean, std, words, vectors, "<f2")
            if t2m_exe:
                p = subprocess.run([t2m_exe, "bundle", "check", out], capture_output=True, text=True)
                check(p.returncode == 0, f"t2m bundle check accepts the float16 bundle: {p.stdout}{p.stderr}")

        # --- refused inputs: each a clear message naming the file -------------------------------------
        class Evil:
            def __reduce__(self):
                return (os.system, ("echo pwned > " + os.path.join(tmp, "pwned"),))
        evil_root = os.path.join(tmp, "evil")
        ck2, glove2, *_ = write_official_tree(evil_root, False)
        path = os.path.join(ck2, "length_est_bigru/model/latest.tar")
        torch.save({"estimator": Evil()}, path)
        rc, err = run_convert(ck2, glove2, os.path.join(evil_root, "b"))
        check(rc != 0 and "refusing global" in err and path in err and not os.path.exists(os.path.join(tmp, "pwned")),
              f"a checkpoint that would run code is refused: {err.strip()}")
        check(not os.path.exists(os.path.join(evil_root, "b")), "nothing written on failure")

        ck3, glove3, *_ = write_official_tree(os.path.join(tmp, "missing"), False)
        p = os.path.join(ck3, "Comp_v6_KLD01/model/latest.tar")
        d = torch.load(p)
        del d["att_layer"]
        torch.save(d, p)
        rc, err = run_convert(ck3, glove3, os.path.join(tmp, "missing", "b"))
        check(rc != 0 and "att_layer" in err and p in err, f"a missing checkpoint key is named: {err.strip()}")

        ck4, glove4, *_ = write_official_tree(os.path.join(tmp, "nanstd"), False)
        sp = os.path.join(ck4, "Comp_v6_KLD01/meta/std.npy")
        s = np.load(sp)
        s[5] = 0.0
        np.save(sp, s)
        rc, err = run_convert(ck4, glove4, os.path.join(tmp, "nanstd", "b"))
        check(rc != 0 and sp in err, f"std <= 0 is refused: {err.strip()}")

        ck5, glove5, *_ = write_official_tree(os.path.join(tmp, "vocab"), False)
        with open(os.path.join(glove5, "our_vab_idx.pkl"), "wb") as f:
            pickle.dump({"sos": 0, "eos": 2, "unk": 1}, f)
        rc, err = run_convert(ck5, glove5, os.path.join(tmp, "vocab", "b"))
        check(rc != 0 and "our_vab_idx.pkl" in err, f"an inconsistent vocabulary index is refused: {err.strip()}")

        ck6, glove6, *_ = write_official_tree(os.path.join(tmp, "trunc"), False)
        p6 = os.path.join(ck6, "text_mot_match/model/finest.tar")
        data = open(p6, "rb").read()
        open(p6, "wb").write(data[: len(data) // 2])
        rc, err = run_convert(ck6, glove6, os.path.join(tmp, "trunc", "b"))
        check(rc != 0 and p6 in err, f"a truncated checkpoint is refused: {err.strip()[:200]}")

        # The same hostile payload and a truncation in the legacy format.
        ck7, glove7, *_ = write_official_tree(os.path.join(tmp, "legacy_bad"), True)
        p7 = os.path.join(ck7, "length_est_bigru/model/latest.tar")
        torch.save({"estimator": Evil()}, p7, _use_new_zipfile_serialization=False)
        rc, err = run_convert(ck7, glove7, os.path.join(tmp, "legacy_bad", "b"))
        check(rc != 0 and "refusing global" in err and not os.path.exists(os.path.join(tmp, "pwned")),
              f"legacy format: a checkpoint that would run code is refused: {err.strip()}")
        ck8, glove8, *_ = write_official_tree(os.path.join(tmp, "legacy_trunc"), True)
        p8 = os.path.join(ck8, "Comp_v6_KLD01/model/latest.tar")
        data = open(p8, "rb").read()
        open(p8, "wb").write(data[: len(data) - 1000])
        rc, err = run_convert(ck8, glove8, os.path.join(tmp, "legacy_trunc", "b"))
        check(rc != 0 and p8 in err, f"legacy format: a truncated checkpoint is refused: {err.strip()[:200]}")

        # The safetensors writer: header length, 8-byte aligned data, offsets contiguous.
        blob = conv.safetensors_bytes({"b": np.arange(3, dtype="<f4"), "a": np.zeros((2, 2), "<f2")})
        n = int.from_bytes(blob[:8], "little")
        hdr = json.loads(blob[8:8 + n])
        check(n % 8 == 0 and hdr["a"]["data_offsets"] == [0, 8] and hdr["b"]["data_offsets"] == [8, 20]
              and len(blob) == 8 + n + 20, "safetensors layout (sorted names, aligned, contiguous offsets)")

    print(f"{len(FAILURES)} failure(s)")
    return 1 if FAILURES else 0


if __name__ == "__main__":
    sys.exit(main())
