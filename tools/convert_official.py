#!/usr/bin/python3
"""Convert the official T2M release (EricGuo5513/text-to-motion checkpoints) into a T2M Studio bundle.

Reads, under --checkpoints (e.g. ./checkpoints/t2m):
  Comp_v6_KLD01/model/latest.tar   keys text_enc seq_pri seq_post seq_dec att_layer mov_enc mov_dec (generator)
  Comp_v6_KLD01/meta/mean.npy, std.npy (the normalisation actually used, std feature-scaled; docs/official_t2m.md §5.6)
  Comp_v6_KLD01/opt.txt            (optional: cross-checked against the shapes, kept in the provenance)
  length_est_bigru/model/latest.tar  key estimator
  text_mot_match/model/finest.tar    keys text_encoder motion_encoder movement_encoder (evaluator)
and under --glove: our_vab_data.npy, our_vab_words.pkl, our_vab_idx.pkl.
Writes the bundle folder described in assets_spec/bundle.md (atomically: a temporary folder next to the
target, renamed into place).

Checkpoints are untrusted pickles: they are read without torch.load, through a restricted unpickler that
resolves only the handful of globals a state_dict needs (torch 1.13's weights_only=True refuses the floats
of the optimizer states these files also hold), so a checkpoint cannot run code. The .pkl vocabulary files may contain no
globals at all. Needs only /usr/bin/python3 with numpy (no torch, no safetensors package).
"""

import argparse
import collections
import datetime
import hashlib
import io
import json
import os
import pickle
import shutil
import struct
import subprocess
import sys
import types

import numpy as np

FORMAT_VERSION = 1

# Checkpoint file (relative to the model folder) -> the keys of its dict that hold state_dicts.
GENERATOR_KEYS = ["text_enc", "seq_pri", "seq_post", "seq_dec", "att_layer", "mov_enc", "mov_dec"]
ESTIMATOR_KEYS = ["estimator"]
EVALUATOR_KEYS = ["text_encoder", "motion_encoder", "movement_encoder"]

# Per skeleton: joints, feature size, fps, unit length, minimum sampled length in codes (docs/official_t2m.md §0).
SKELETONS = {
    "t2m": {"joints": 22, "feature_dim": 263, "fps": 20.0, "unit_length": 4, "min_sample_codes": 10,
            "comp_name": "Comp_v6_KLD01", "data": "HumanML3D"},
    "kit": {"joints": 21, "feature_dim": 251, "fps": 12.5, "unit_length": 4, "min_sample_codes": 6,
            "comp_name": "Comp_v6_KLD005", "data": "KIT-ML"},
}


class ConversionError(Exception):
    pass


# ---------------------------------------------------------------------------------------------------
# Restricted checkpoint reading (no torch.load: Debian's torch 1.13 replaces a custom pickle_module by the
# plain pickle module unless weights_only=True, and weights_only=True rejects the floats of the optimizer
# states in these files). Both torch.save formats are read here: the zip archive (<prefix>/data.pkl plus
# <prefix>/data/<key> storages) and the legacy stream (magic, protocol, sys_info, data pickle, storage keys,
# raw storages). Tensors come back as numpy arrays; only the globals a state_dict needs resolve, to
# functions of this file.

_STORAGE_DTYPES = {"FloatStorage": "<f4", "DoubleStorage": "<f8", "HalfStorage": "<f2", "BFloat16Storage": "bf16",
                   "LongStorage": "<i8", "IntStorage": "<i4", "ShortStorage": "<i2", "CharStorage": "i1",
                   "ByteStorage": "u1", "BoolStorage": "?"}
_LEGACY_MAGIC = 0x1950A86A20F9469CFC6C
_LEGACY_PROTOCOL = 1001


class _StorageType:
    def __init__(self, name):
        self.name = name
        self.dtype = _STORAGE_DTYPES[name]

    def itemsize(self):
        return 2 if self.dtype == "bf16" else np.dtype(self.dtype).itemsize

    def decode(self, raw, numel, where):
        if len(raw) < numel * self.itemsize():
            raise ConversionError(f"{where}: storage has {len(raw)} bytes, needs {numel * self.itemsize()}")
        raw = raw[: numel * self.itemsize()]
        if self.dtype == "bf16":  # numpy has no bfloat16: widen to float32 bit-exactly
            return (np.frombuffer(raw, dtype="<u2").astype("<u4") << 16).view("<f4")
        return np.frombuffer(raw, dtype=self.dtype)


def _rebuild_tensor(storage, offset, size, stride, *unused):
    size, stride = tuple(int(x) for x in size), tuple(int(x) for x in stride)
    if not size:
        return np.array(storage[offset], copy=True)
    extent = offset + 1 + sum((n - 1) * st for n, st in zip(size, stride) if n > 0)
    if any(n == 0 for n in size):
        return np.zeros(size, dtype=storage.dtype)
    if extent > storage.size or offset < 0 or any(st < 0 for st in stride):
        raise pickle.UnpicklingError(f"tensor of size {size} stride {stride} offset {offset} does not fit its "
                                     f"storage of {storage.size} elements")
    item = storage.dtype.itemsize
    view = np.lib.stride_tricks.as_strided(storage[offset:], shape=size, strides=[st * item for st in stride])
    return np.array(view, copy=True)


def _rebuild_parameter(data, *unused):
    return data


_SAFE_GLOBALS = {
    ("collections", "OrderedDict"): collections.OrderedDict,
    ("torch._utils", "_rebuild_tensor"): lambda storage, offset, size, stride: _rebuild_tensor(
        storage, offset, size, stride),
    ("torch._utils", "_rebuild_tensor_v2"): _rebuild_tensor,
    ("torch._utils", "_rebuild_parameter"): _rebuild_parameter,
    ("torch._utils", "_rebuild_parameter_with_state"): _rebuild_parameter,
}


class _CheckpointUnpickler(pickle.Unpickler):
    def __init__(self, f, load_storage):
        super().__init__(f, encoding="utf-8")
        self._load_storage = load_storage

    def find_class(self, module, name):
        if (module, name) in _SAFE_GLOBALS:
            return _SAFE_GLOBALS[(module, name)]
        if module in ("torch", "torch.cuda") and name in _STORAGE_DTYPES:
            return _StorageType(name)
        raise pickle.UnpicklingError(f"refusing global {module}.{name} (not part of a state_dict)")

    def persistent_load(self, pid):
        if not isinstance(pid, tuple) or len(pid) < 5 or pid[0] not in ("storage", b"storage"):
            raise pickle.UnpicklingError(f"unexpected persistent id {pid!r:.80}")
        if not isinstance(pid[1], _StorageType):
            raise pickle.UnpicklingError(f"persistent id names no storage type: {pid!r:.80}")
        return self._load_storage(pid)


def _load_zip_checkpoint(path):
    import zipfile
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
        pkl = [n for n in names if n.endswith("/data.pkl") and n.count("/") == 1]
        if len(pkl) != 1:
            raise ConversionError(f"{path}: not a torch.save archive (no single <prefix>/data.pkl)")
        prefix = pkl[0][: -len("data.pkl")]
        cache = {}

        def load_storage(pid):
            storage_type, key, numel = pid[1], str(pid[2]), int(pid[4])
            if key not in cache:
                member = f"{prefix}data/{key}"
                if member not in names:
                    raise pickle.UnpicklingError(f"storage {member} is missing from the archive")
                cache[key] = storage_type.decode(z.read(member), numel, f"{path}: {member}")
            return cache[key]

        return _CheckpointUnpickler(io.BytesIO(z.read(pkl[0])), load_storage).load()


def _load_legacy_checkpoint(path):
    with open(path, "rb") as f:
        plain = lambda: _NoGlobalsUnpickler(f, encoding="utf-8").load()  # noqa: E731
        if plain() != _LEGACY_MAGIC:
            raise ConversionError(f"{path}: neither a zip archive nor a legacy torch.save file (bad magic)")
        if plain() != _LEGACY_PROTOCOL:
            raise ConversionError(f"{path}: unsupported legacy torch.save protocol")
        sys_info = plain()
        if isinstance(sys_info, dict) and not sys_info.get("little_endian", True):
            raise ConversionError(f"{path}: big-endian checkpoints are not supported")
        wanted = {}  # root key -> (storage type, numel); filled while the data pickle is read

        def load_storage(pid):
            storage_type, root_key, numel, view = pid[1], str(pid[2]), int(pid[4]), pid[5] if len(pid) > 5 else None
            wanted.setdefault(root_key, [storage_type, numel, []])
            holder = wanted[root_key]
            cell = {"view": view}
            holder[2].append(cell)
            return _LazyStorage(cell)

        result = _CheckpointUnpickler(f, load_storage).load()
        keys = plain()
        if not isinstance(keys, list):
            raise ConversionError(f"{path}: corrupt storage key list")
        for key in keys:
            header = f.read(8)
            if len(header) != 8:
                raise ConversionError(f"{path}: truncated before storage {key}")
            (numel,) = struct.unpack("<q", header)
            if str(key) not in wanted:
                raise ConversionError(f"{path}: storage {key} is not referenced")
            storage_type = wanted[str(key)][0]
            raw = f.read(numel * storage_type.itemsize())
            arr = storage_type.decode(raw, numel, f"{path}: storage {key}")
            for cell in wanted[str(key)][2]:
                view = cell["view"]
                cell["array"] = arr if view is None else arr[int(view[1]): int(view[1]) + int(view[2])]
    return _resolve_lazy(result)


class _LazyStorage:
    """Legacy files store the raw storages after the data pickle: tensors are rebuilt once they are read."""

    def __init__(self, cell):
        self.cell = cell


class _LazyTensor:
    def __init__(self, storage, args):
        self.storage, self.args = storage, args


def _resolve_lazy(obj):
    if isinstance(obj, _LazyTensor):
        return _rebuild_tensor(obj.storage.cell["array"], *obj.args)
    if isinstance(obj, dict):
        out = type(obj)() if isinstance(obj, collections.OrderedDict) else {}
        for k, v in obj.items():
            out[k] = _resolve_lazy(v)
        return out
    if isinstance(obj, list):
        return [_resolve_lazy(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(_resolve_lazy(v) for v in obj)
    return obj


def _rebuild_any(storage, offset, size, stride, *unused):
    if isinstance(storage, _LazyStorage):
        return _LazyTensor(storage, (offset, size, stride))
    return _rebuild_tensor(storage, offset, size, stride)


_SAFE_GLOBALS[("torch._utils", "_rebuild_tensor_v2")] = _rebuild_any
_SAFE_GLOBALS[("torch._utils", "_rebuild_tensor")] = lambda storage, offset, size, stride: _rebuild_any(
    storage, offset, size, stride)


def load_checkpoint(path):
    """The dict a torch.save checkpoint holds, tensors as numpy arrays; refuses anything but plain data."""
    import zipfile
    if not os.path.isfile(path):
        raise ConversionError(f"{path}: file not found")
    with open(path, "rb") as f:
        looks_zip = f.read(4) == b"PK\x03\x04"
    if looks_zip and not zipfile.is_zipfile(path):
        raise ConversionError(f"{path}: truncated or corrupt zip archive (no central directory)")
    try:
        obj = _load_zip_checkpoint(path) if looks_zip else _load_legacy_checkpoint(path)
    except ConversionError:
        raise
    except Exception as e:  # noqa: BLE001 (every failure becomes one clear message)
        raise ConversionError(f"{path}: cannot read checkpoint: {e}") from None
    if not isinstance(obj, dict):
        raise ConversionError(f"{path}: expected a dict of state_dicts, got {type(obj).__name__}")
    return obj


class _NoGlobalsUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        raise pickle.UnpicklingError(f"refusing global {module}.{name} (a vocabulary pickle holds only "
                                     "lists, dicts, strings and ints)")


def load_plain_pickle(path):
    if not os.path.isfile(path):
        raise ConversionError(f"{path}: file not found")
    try:
        with open(path, "rb") as f:
            return _NoGlobalsUnpickler(f, encoding="latin1").load()
    except Exception as e:  # noqa: BLE001
        raise ConversionError(f"{path}: cannot read pickle: {e}") from None


def load_npy(path):
    if not os.path.isfile(path):
        raise ConversionError(f"{path}: file not found")
    try:
        return np.load(path, allow_pickle=False)
    except Exception as e:  # noqa: BLE001
        raise ConversionError(f"{path}: cannot read .npy: {e}") from None


# ---------------------------------------------------------------------------------------------------
# Safetensors (written here with struct + json: the format is an 8-byte little-endian header length, a
# JSON header and the raw little-endian tensor bytes)

_ST_DTYPES = {np.dtype("<f4"): "F32", np.dtype("<f2"): "F16", np.dtype("<f8"): "F64", np.dtype("<i8"): "I64"}


def safetensors_bytes(tensors, metadata=None):
    """tensors: name -> numpy array (C order, little-endian). Names are sorted, data laid out in that order."""
    header = {}
    if metadata:
        header["__metadata__"] = {str(k): str(v) for k, v in metadata.items()}
    blobs = []
    offset = 0
    for name in sorted(tensors):
        arr = np.ascontiguousarray(tensors[name])
        dt = arr.dtype.newbyteorder("<") if arr.dtype.byteorder == ">" else arr.dtype
        arr = arr.astype(dt, copy=False)
        if np.dtype(dt) not in _ST_DTYPES:
            raise ConversionError(f"{name}: unsupported dtype {arr.dtype}")
        raw = arr.tobytes(order="C")
        header[name] = {"dtype": _ST_DTYPES[np.dtype(dt)], "shape": list(arr.shape),
                        "data_offsets": [offset, offset + len(raw)]}
        blobs.append(raw)
        offset += len(raw)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * ((8 - len(text) % 8) % 8)  # pad so the data starts 8-byte aligned
    return struct.pack("<Q", len(text)) + text + b"".join(blobs)


def read_safetensors(path):
    """name -> numpy array (for checks and tests)."""
    with open(path, "rb") as f:
        data = f.read()
    (n,) = struct.unpack("<Q", data[:8])
    header = json.loads(data[8:8 + n])
    names = {"F32": "<f4", "F16": "<f2", "F64": "<f8", "I64": "<i8"}
    out = {}
    for name, info in header.items():
        if name == "__metadata__":
            continue
        a, b = info["data_offsets"]
        out[name] = np.frombuffer(data[8 + n + a:8 + n + b], dtype=names[info["dtype"]]).reshape(info["shape"])
    return out


# ---------------------------------------------------------------------------------------------------
# Network configuration from the tensor shapes (authoritative; opt.txt is only cross-checked)

def _shape(weights, name):
    if name not in weights:
        raise ConversionError(f"missing tensor {name}")
    return list(weights[name].shape)


def _count_layers(weights, prefix):
    n = 0
    while f"{prefix}.gru.{n}.weight_ih" in weights:
        n += 1
    return n


# The official sizes (model/net_config.h NetConfig::t2m()), written for components a bundle lacks so that
# the network object is always complete.
OFFICIAL_SIZES = {"dim_len_hidden": 512, "num_classes": 50, "dim_coemb_hidden": 512, "dim_text_hidden_eval": 512,
                  "dim_motion_hidden_eval": 1024}


def infer_network(weights, components):
    """NetConfig (model/net_config.h) field names; the values read off the tensor shapes."""
    s = lambda name: _shape(weights, name)  # noqa: E731
    layers = {p: _count_layers(weights, p) for p in ("seq_pri", "seq_post", "seq_dec")}
    if len(set(layers.values())) != 1 or layers["seq_pri"] < 1:
        raise ConversionError(f"GRU layer counts differ or are zero: {layers} (NetConfig has one n_layers)")
    net = collections.OrderedDict()
    net["dim_pose"] = s("mov_dec.out_net.weight")[0]
    net["unit_length"] = 4
    net["dim_word"] = s("text_enc.input_emb.weight")[1]
    net["dim_pos_ohot"] = s("text_enc.pos_emb.weight")[1]
    net["dim_text_hidden"] = s("text_enc.input_emb.weight")[0]
    net["dim_att_vec"] = s("att_layer.W_v.weight")[0]
    net["dim_z"] = s("seq_pri.mu_net.weight")[0]
    net["dim_movement_enc_hidden"] = s("mov_enc.main.0.weight")[0]
    net["dim_movement_dec_hidden"] = s("mov_dec.main.0.weight")[1]
    net["dim_movement_latent"] = s("mov_enc.out_net.weight")[0]
    net["dim_pri_hidden"] = s("seq_pri.emb.0.weight")[0]
    net["dim_dec_hidden"] = s("seq_dec.emb.0.weight")[0]
    net["dim_pos_hidden"] = s("seq_post.emb.0.weight")[0]
    net["n_layers"] = layers["seq_pri"]
    net.update(OFFICIAL_SIZES)
    if "length_estimator" in components:
        net["dim_len_hidden"] = s("estimator.input_emb.weight")[0]
        net["num_classes"] = s("estimator.output.9.weight")[0]
    if "evaluator" in components:
        net["dim_coemb_hidden"] = s("text_encoder.output_net.3.weight")[0]
        net["dim_text_hidden_eval"] = s("text_encoder.input_emb.weight")[0]
        net["dim_motion_hidden_eval"] = s("motion_encoder.input_emb.weight")[0]
    net["max_pe_len"] = s("seq_pri.positional_encoder.pe")[0]
    return net


def read_opt_txt(path):
    """The official opt.txt (key: value lines between the header and footer), values kept as strings."""
    opts = collections.OrderedDict()
    with open(path, "r", encoding="utf-8") as f:
        for line in f:
            line = line.rstrip("\n")
            if line.startswith("---") or ": " not in line:
                continue
            k, v = line.split(": ", 1)
            opts[k.strip()] = v.strip()
    return opts


def cross_check_opt(opts, net, path):
    problems = []
    for key, ours in [("dim_text_hidden", "dim_text_hidden"), ("dim_att_vec", "dim_att_vec"), ("dim_z", "dim_z"),
                      ("dim_movement_enc_hidden", "dim_movement_enc_hidden"),
                      ("dim_movement_dec_hidden", "dim_movement_dec_hidden"),
                      ("dim_movement_latent", "dim_movement_latent"), ("dim_pri_hidden", "dim_pri_hidden"),
                      ("dim_pos_hidden", "dim_pos_hidden"), ("dim_dec_hidden", "dim_dec_hidden"),
                      ("n_layers_pri", "n_layers"), ("n_layers_pos", "n_layers"), ("n_layers_dec", "n_layers"),
                      ("unit_length", "unit_length")]:
        if key in opts and opts[key].isdigit() and int(opts[key]) != net[ours]:
            problems.append(f"{path}: {key}: opt.txt says {opts[key]}, the checkpoint has {net[ours]}")
    if problems:
        raise ConversionError("\n".join(problems))


# ---------------------------------------------------------------------------------------------------

def collect_state_dicts(ckpt, keys, path):
    out = {}
    missing = [k for k in keys if k not in ckpt]
    if missing:
        raise ConversionError(f"{path}: missing checkpoint keys {missing} (has {sorted(ckpt.keys())})")
    for key in keys:
        sd = ckpt[key]
        if not isinstance(sd, dict):
            raise ConversionError(f"{path}: {key}: expected a state_dict, got {type(sd).__name__}")
        for name, arr in sd.items():
            if not isinstance(arr, np.ndarray):
                raise ConversionError(f"{path}: {key}.{name}: not a tensor ({type(arr).__name__})")
            if arr.dtype.kind != "f":
                raise ConversionError(f"{path}: {key}.{name}: dtype {arr.dtype}, expected floating point")
            if not np.all(np.isfinite(arr)):
                raise ConversionError(f"{path}: {key}.{name}: contains NaN or infinity")
            out[f"{key}.{name}"] = arr
    return out


def load_vocabulary(glove_dir, dim_word):
    words = load_plain_pickle(os.path.join(glove_dir, "our_vab_words.pkl"))
    idx = load_plain_pickle(os.path.join(glove_dir, "our_vab_idx.pkl"))
    data_path = os.path.join(glove_dir, "our_vab_data.npy")
    vectors = load_npy(data_path)
    if not isinstance(words, (list, tuple)) or not all(isinstance(w, str) for w in words):
        raise ConversionError(f"{glove_dir}/our_vab_words.pkl: expected a list of strings")
    if not isinstance(idx, dict):
        raise ConversionError(f"{glove_dir}/our_vab_idx.pkl: expected a dict word -> index")
    for i, w in enumerate(words):
        if not w or any(c.isspace() for c in w):
            raise ConversionError(f"{glove_dir}/our_vab_words.pkl: word {i} {w!r} is empty or has white space")
        if idx.get(w) != i:
            raise ConversionError(f"{glove_dir}/our_vab_idx.pkl: {w!r} maps to {idx.get(w)}, its position in "
                                  f"our_vab_words.pkl is {i}")
    if len(idx) != len(words):
        raise ConversionError(f"{glove_dir}/our_vab_idx.pkl: {len(idx)} entries, our_vab_words.pkl has {len(words)}")
    if vectors.ndim != 2 or vectors.shape != (len(words), dim_word):
        raise ConversionError(f"{data_path}: shape {vectors.shape}, expected ({len(words)}, {dim_word})")
    if not np.all(np.isfinite(vectors)):
        raise ConversionError(f"{data_path}: contains NaN or infinity")
    for needed in ("sos", "eos", "unk"):
        if needed not in idx:
            raise ConversionError(f"{glove_dir}/our_vab_words.pkl: the vocabulary lacks {needed!r}")
    return list(words), vectors.astype("<f4")


def load_statistics(meta_dir, feature_dim):
    out = []
    for name in ("mean.npy", "std.npy"):
        path = os.path.join(meta_dir, name)
        a = load_npy(path)
        if a.shape != (feature_dim,):
            raise ConversionError(f"{path}: shape {a.shape}, expected ({feature_dim},)")
        if not np.all(np.isfinite(a)):
            raise ConversionError(f"{path}: contains NaN or infinity")
        out.append(a.astype("<f4"))
    if np.any(out[1] <= 0):
        raise ConversionError(f"{os.path.join(meta_dir, 'std.npy')}: entry {int(np.argmin(out[1]))} is <= 0")
    return out


def npy_bytes(arr):
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(arr), allow_pickle=False)
    return buf.getvalue()


def code_version():
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    try:
        rev = subprocess.run(["git", "-C", root, "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=10)
        if rev.returncode == 0 and rev.stdout.strip():
            return "t2m-studio " + rev.stdout.strip()
    except (OSError, subprocess.SubprocessError):
        pass
    return "t2m-studio (unknown revision)"


def write_file_synced(path, data):
    with open(path, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())


def write_bundle(out_dir, files, info):
    """files: file name -> bytes. Writes into a temporary folder next to out_dir, then renames it into place
    (an existing bundle is moved aside first and removed only after the new one is in place)."""
    out_dir = os.path.abspath(out_dir)
    parent, base = os.path.split(out_dir)
    if not os.path.isdir(parent):
        raise ConversionError(f"{parent}: output parent folder does not exist")
    tmp = os.path.join(parent, f".{base}.tmp.{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    os.mkdir(tmp)
    try:
        manifest = {}
        for name in sorted(files):
            write_file_synced(os.path.join(tmp, name), files[name])
            manifest[name] = {"sha256": hashlib.sha256(files[name]).hexdigest(), "bytes": len(files[name])}
        info = dict(info)
        info["manifest"] = manifest
        write_file_synced(os.path.join(tmp, "bundle.json"), (json.dumps(info, indent=2) + "\n").encode("utf-8"))
        old = None
        if os.path.exists(out_dir):
            if not os.path.isfile(os.path.join(out_dir, "bundle.json")):
                raise ConversionError(f"{out_dir}: exists and is not a bundle; refusing to replace it")
            old = os.path.join(parent, f".{base}.old.{os.getpid()}")
            os.rename(out_dir, old)
        os.rename(tmp, out_dir)
        if old:
            shutil.rmtree(old, ignore_errors=True)
        return info
        dfd = os.open(parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def convert(args, argv):
    skel = SKELETONS[args.dataset]
    comp_name = args.comp_name or skel["comp_name"]
    comp_dir = os.path.join(args.checkpoints, comp_name)
    comp_path = os.path.join(comp_dir, "model", "latest.tar")
    weights = collect_state_dicts(load_checkpoint(comp_path), GENERATOR_KEYS, comp_path)
    components = ["generator"]
    sources = {"generator": comp_path}
    if not args.no_estimator:
        p = os.path.join(args.checkpoints, args.length_name, "model", "latest.tar")
        weights.update(collect_state_dicts(load_checkpoint(p), ESTIMATOR_KEYS, p))
        components.append("length_estimator")
        sources["length_estimator"] = p
    if not args.no_evaluator:
        p = os.path.join(args.checkpoints, args.eval_name, "model", "finest.tar")
        weights.update(collect_state_dicts(load_checkpoint(p), EVALUATOR_KEYS, p))
        components.append("evaluator")
        sources["evaluator"] = p

    net = infer_network(weights, components)
    if net["dim_pose"] != skel["feature_dim"]:
        raise ConversionError(f"{comp_path}: mov_dec.out_net.weight: feature size {net['dim_pose']}, but the "
                              f"{args.dataset} skeleton has {skel['feature_dim']}")
    opt_path = os.path.join(comp_dir, "opt.txt")
    opts = read_opt_txt(opt_path) if os.path.isfile(opt_path) else None
    if opts is not None:
        cross_check_opt(opts, net, opt_path)

    mean, std = load_statistics(os.path.join(comp_dir, "meta"), skel["feature_dim"])
    words, vectors = load_vocabulary(args.glove, net["dim_word"])

    store = np.float16 if args.dtype == "float16" else np.float32
    if store == np.float16:
        for name, arr in weights.items():
            if np.any(np.abs(arr) > 65504.0):
                raise ConversionError(f"{name}: values beyond the float16 range; convert with --dtype float32")
    tensors = {name: arr.astype(store) for name, arr in weights.items()}
    files = {
        "weights.safetensors": safetensors_bytes(tensors, {"format": "pt", "source": "official T2M checkpoints"}),
        "mean.npy": npy_bytes(mean),
        "std.npy": npy_bytes(std),
        "words.txt": ("\n".join(words) + "\n").encode("utf-8"),
        "word_vectors.npy": npy_bytes(vectors),
    }
    info = collections.OrderedDict()
    info["format"] = "t2m-bundle"
    info["format_version"] = FORMAT_VERSION
    info["skeleton"] = args.dataset
    info["feature_dim"] = skel["feature_dim"]
    info["unit_length"] = skel["unit_length"]
    info["fps"] = skel["fps"]
    info["min_sample_codes"] = skel["min_sample_codes"]
    info["weights_dtype"] = "F16" if store == np.float16 else "F32"
    info["components"] = components
    info["network"] = net
    info["vocabulary"] = {"size": len(words), "dim": int(vectors.shape[1])}
    prov = collections.OrderedDict()
    prov["source"] = "official release of EricGuo5513/text-to-motion"
    prov["data"] = skel["data"]
    prov["commands"] = [" ".join(["tools/convert_official.py"] + list(argv))]
    prov["code_version"] = code_version()
    prov["created"] = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    prov["training_time_s"] = None
    prov["checkpoints"] = sources
    prov["statistics"] = ("official Comp meta/mean.npy and meta/std.npy (std divided by 25 on the root and "
                          "foot-contact dims by the training scripts)")
    if opts is not None:
        prov["official_options"] = opts
    info["provenance"] = prov
    info["metrics"] = []
    return write_bundle(args.out, files, info)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoints", required=True, help="the official checkpoints/<dataset> folder")
    ap.add_argument("--glove", required=True, help="the official glove/ folder")
    ap.add_argument("--dataset", choices=sorted(SKELETONS), default="t2m")
    ap.add_argument("--out", required=True, help="the bundle folder to write")
    ap.add_argument("--comp-name", default=None, help="generator model folder (default Comp_v6_KLD01 / "
                                                      "Comp_v6_KLD005)")
    ap.add_argument("--length-name", default="length_est_bigru")
    ap.add_argument("--eval-name", default="text_mot_match")
    ap.add_argument("--no-estimator", action="store_true", help="leave the length estimator out")
    ap.add_argument("--no-evaluator", action="store_true", help="leave the evaluator out")
    ap.add_argument("--dtype", choices=["float32", "float16"], default="float32", help="weight storage")
    argv = sys.argv[1:] if argv is None else argv
    args = ap.parse_args(argv)
    try:
        info = convert(args, argv)
    except ConversionError as e:
        print(f"convert_official: error: {e}", file=sys.stderr)
        return 1
    n = sum(1 for _ in info["manifest"])
    print(f"wrote {args.out}: {info['skeleton']}, components {', '.join(info['components'])}, {n} files")
    return 0


if __name__ == "__main__":
    sys.exit(main())
