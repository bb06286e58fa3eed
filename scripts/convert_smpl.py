#!/usr/bin/python3
"""Converts an SMPL-format .npz model (that you are licensed to use) into SimulCap's .body.

Usage: scripts/convert_smpl.py INPUT.npz OUTPUT.body [--shapes N] [--name NAME] [--allow-pickle]

Input keys (SMPL's common .npz layout, n vertices, B shape coefficients):
  v_template (n, 3)      template in SMPL's T-pose rest, metres
  f (m, 3)               triangles
  shapedirs (n, 3, B)    shape blend shapes
  J_regressor (24, n)    dense, or a pickled scipy.sparse matrix (needs --allow-pickle and
                         python3-scipy; pickles run code: only for files you trust)
  weights (n, 24)        LBS weights
  kintree_table (2, 24)  row 0: parents (root: -1 or 2^32 - 1), must be SMPL's tree
Other keys (posedirs, J, ...) are ignored.

What changes on the way (recorded in the file's "source" field):
  - pose blend shapes (posedirs) are dropped: SimulCap's model is template + shape + LBS;
  - skin weights keep the 4 largest per vertex, renormalised to sum to 1;
  - joint regressor rows keep their nonzeros, renormalised to sum to 1;
  - part labels come from each vertex's dominant joint (the body part that joint moves);
  - only the first N shape coefficients are kept with --shapes N (default: all).

Output: the .body format of libcore/body/README.md (magic, little-endian uint64 header
length, JSON header, 16-byte aligned little-endian blocks), written atomically.
Exit codes: 0 ok, 2 bad input (message names the file and the problem, nothing written).
Runs with /usr/bin/python3 and Debian's python3-numpy.
"""

import argparse
import json
import os
import struct
import sys

import numpy as np

JOINT_NAMES = [
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2",
    "left_ankle", "right_ankle", "spine3", "left_foot", "right_foot", "neck", "left_collar",
    "right_collar", "head", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow",
    "left_wrist", "right_wrist", "left_hand", "right_hand",
]
JOINT_PARENTS = [-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21]
PART_NAMES = [
    "head", "neck", "torso", "left_upper_arm", "right_upper_arm", "left_forearm",
    "right_forearm", "left_hand", "right_hand", "pelvis", "left_thigh", "right_thigh",
    "left_shin", "right_shin", "left_foot", "right_foot",
]
# The body part each joint's rotation moves (its dominant-weight vertices lie there).
JOINT_PART = [
    "pelvis", "left_thigh", "right_thigh", "torso", "left_shin", "right_shin", "torso",
    "left_foot", "right_foot", "torso", "left_foot", "right_foot", "neck", "torso", "torso",
    "head", "left_upper_arm", "right_upper_arm", "left_forearm", "right_forearm", "left_hand",
    "right_hand", "left_hand", "right_hand",
]
MAGIC = b"SCBODY\n\0"
MAX_INFLUENCES = 4
ALIGN = 16


class InputError(Exception):
    pass


def align_up(x):
    return (x + ALIGN - 1) // ALIGN * ALIGN


def load_array(npz, key, path):
    if key not in npz.files:
        raise InputError(f"missing key '{key}'")
    try:
        return npz[key]
    except ValueError as e:  # object array without allow_pickle
        raise InputError(f"key '{key}' holds a pickled object ({e}); rerun with --allow-pickle "
                         "if you trust the file (needs python3-scipy for sparse matrices)")


def dense_regressor(arr):
    if arr.dtype == object:
        obj = arr.item() if arr.shape == () else arr
        if hasattr(obj, "toarray"):
            obj = obj.toarray()
        arr = np.asarray(obj)
    return np.asarray(arr, dtype=np.float64)


def convert(path, shapes, name, allow_pickle):
    try:
        npz = np.load(path, allow_pickle=allow_pickle)
    except (OSError, ValueError) as e:
        raise InputError(f"cannot read as .npz ({e})")
    v = np.asarray(load_array(npz, "v_template", path), dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise InputError(f"v_template has shape {v.shape}, expected (n, 3)")
    n = v.shape[0]
    f = np.asarray(load_array(npz, "f", path)).astype(np.int64)
    if f.ndim != 2 or f.shape[1] != 3:
        raise InputError(f"f has shape {f.shape}, expected (m, 3)")
    if f.size and (f.min() < 0 or f.max() >= n):
        bad = int(np.argmax((f < 0).any(axis=1) | (f >= n).any(axis=1)))
        raise InputError(f"face {bad} refers to a vertex outside 0..{n - 1}")
    sd = np.asarray(load_array(npz, "shapedirs", path), dtype=np.float64)
    if sd.ndim != 3 or sd.shape[0] != n or sd.shape[1] != 3:
        raise InputError(f"shapedirs has shape {sd.shape}, expected ({n}, 3, B)")
    if shapes is not None:
        if shapes > sd.shape[2]:
            raise InputError(f"--shapes {shapes} but the file has {sd.shape[2]} shape coefficients")
        sd = sd[:, :, :shapes]
    b = sd.shape[2]
    reg = dense_regressor(load_array(npz, "J_regressor", path))
    if reg.shape != (24, n):
        raise InputError(f"J_regressor has shape {reg.shape}, expected (24, {n})")
    w = np.asarray(load_array(npz, "weights", path), dtype=np.float64)
    if w.shape != (n, 24):
        raise InputError(f"weights has shape {w.shape}, expected ({n}, 24)")
    kt = np.asarray(load_array(npz, "kintree_table", path)).astype(np.int64)
    if kt.shape != (2, 24):
        raise InputError(f"kintree_table has shape {kt.shape}, expected (2, 24) (SMPL's 24 joints)")
    parents = {int(kt[1, k]): int(kt[0, k]) for k in range(24)}
    for k in range(24):
        p = parents.get(k)
        p = -1 if p is not None and (p < 0 or p >= 2**31) else p
        if p != JOINT_PARENTS[k]:
            raise InputError(f"kintree_table: joint {k} ({JOINT_NAMES[k]}) has parent {p}, "
                             f"SMPL's tree has {JOINT_PARENTS[k]}")
    for key, arr in (("v_template", v), ("shapedirs", sd), ("J_regressor", reg), ("weights", w)):
        if not np.all(np.isfinite(arr)):
            raise InputError(f"{key} has non-finite values")
    if (w < 0).any():
        bad = int(np.argmax((w < 0).any(axis=1)))
        raise InputError(f"vertex {bad}: negative skin weight")

    # Skin weights: 4 largest per vertex, renormalised; empty slots joint 0 weight 0.
    order = np.argsort(-w, axis=1, kind="stable")[:, :MAX_INFLUENCES]
    top = np.take_along_axis(w, order, axis=1)
    sums = top.sum(axis=1)
    if (sums <= 0).any():
        raise InputError(f"vertex {int(np.argmax(sums <= 0))}: all skin weights are zero")
    top = top / sums[:, None]
    skin_joints = np.where(top > 0, order, 0).astype(np.uint8)
    skin_weights = top.astype(np.float32)
    # Renormalise again in float32 so the stored weights sum to 1 within float rounding.
    skin_weights /= skin_weights.sum(axis=1, keepdims=True)
    dominant = order[:, 0]
    part_index = {p: i for i, p in enumerate(PART_NAMES)}
    labels = np.array([part_index[JOINT_PART[j]] for j in dominant], dtype=np.uint8)

    # Regressor rows: nonzeros, renormalised.
    offsets, rverts, rweights = [0], [], []
    max_dev = 0.0
    for k in range(24):
        nz = np.nonzero(reg[k])[0]
        if nz.size == 0:
            raise InputError(f"J_regressor row {k} ({JOINT_NAMES[k]}) is empty")
        row = reg[k, nz]
        total = row.sum()
        if abs(total) < 1e-12:
            raise InputError(f"J_regressor row {k} ({JOINT_NAMES[k]}) sums to 0")
        max_dev = max(max_dev, abs(total - 1.0))
        rverts.append(nz.astype(np.int32))
        rweights.append((row / total).astype(np.float32))
        offsets.append(offsets[-1] + nz.size)
    rverts = np.concatenate(rverts)
    rweights = np.concatenate(rweights)

    source = (f"converted from {os.path.basename(path)} by scripts/convert_smpl.py; pose blend "
              "shapes (posedirs) dropped; skin weights truncated to the top 4 per vertex and "
              "renormalised; part labels from the dominant joint")
    if max_dev > 1e-6:
        source += f"; joint regressor rows renormalised (largest deviation {max_dev:.3g})"
    blocks = [
        ("template_vertices", v.astype("<f4"), [n, 3]),
        ("faces", f.astype("<i4"), [int(f.shape[0]), 3]),
        # [B][n][3]: each shape direction contiguous, vertex-major.
        ("shape_dirs", np.ascontiguousarray(sd.transpose(2, 0, 1)).astype("<f4"), [b, n, 3]),
        ("regressor_offsets", np.asarray(offsets, dtype="<i4"), [25]),
        ("regressor_vertices", rverts.astype("<i4"), [int(rverts.size)]),
        ("regressor_weights", rweights.astype("<f4"), [int(rweights.size)]),
        ("skin_joints", skin_joints, [n, MAX_INFLUENCES]),
        ("skin_weights", skin_weights.astype("<f4"), [n, MAX_INFLUENCES]),
        ("part_labels", labels, [n]),
    ]
    dtypes = {"<f4": "float32", "<i4": "int32", "|u1": "uint8"}
    data = bytearray()
    entries = {}
    for key, arr, shape in blocks:
        raw = np.ascontiguousarray(arr).tobytes()
        offset = align_up(len(data))
        data.extend(b"\0" * (offset - len(data)))
        data.extend(raw)
        entries[key] = {"dtype": dtypes[arr.dtype.str], "shape": shape, "offset": offset,
                        "bytes": len(raw)}
    header = {
        "format": "simulcap-body", "version": 1, "name": name, "source": source,
        "vertex_count": n, "face_count": int(f.shape[0]), "shape_count": b,
        "shape_names": [f"beta_{i}" for i in range(b)], "joint_names": JOINT_NAMES,
        "joint_parents": JOINT_PARENTS, "part_names": PART_NAMES,
        "max_influences": MAX_INFLUENCES, "blocks": entries,
    }
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * (align_up(16 + len(text)) - 16 - len(text))
    return MAGIC + struct.pack("<Q", len(text)) + text + bytes(data)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("input")
    parser.add_argument("output")
    parser.add_argument("--shapes", type=int, default=None, help="keep the first N coefficients")
    parser.add_argument("--name", default=None, help="model name (default: the input's stem)")
    parser.add_argument("--allow-pickle", action="store_true",
                        help="allow pickled objects (sparse J_regressor); trusted files only")
    args = parser.parse_args()
    if args.shapes is not None and args.shapes < 0:
        parser.error("--shapes must be >= 0")
    name = args.name or os.path.splitext(os.path.basename(args.input))[0]
    try:
        if not os.path.isfile(args.input):
            raise InputError("file is missing")
        blob = convert(args.input, args.shapes, name, args.allow_pickle)
    except InputError as e:
        print(f"convert_smpl: {args.input}: {e}", file=sys.stderr)
        return 2
    out_dir = os.path.dirname(os.path.abspath(args.output))
    tmp = os.path.join(out_dir, f".{os.path.basename(args.output)}.tmp{os.getpid()}")
    try:
        with open(tmp, "wb") as fh:
            fh.write(blob)
        os.replace(tmp, args.output)
    except OSError as e:
        if os.path.exists(tmp):
            os.remove(tmp)
        print(f"convert_smpl: {args.output}: cannot write ({e})", file=sys.stderr)
        return 1
    print(f"convert_smpl: wrote {args.output} ({len(blob)} bytes)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
