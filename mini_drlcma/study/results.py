"""The files of a trial: its result (:class:`~mini_drlcma.finetune.TrialResult`) and policies.

A policy's file (``.npz``, no pickle) holds its parameters and its architecture
(:func:`save_policy`, :func:`load_policy`); every file is written atomically
(a temporary file beside it, then ``os.replace``), with the mode the umask gives.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import fields

import numpy as np

from ..finetune import TrialResult
from ..mlp import MLP
from ..policy import Policy
from ..variants.conv import ConvNet
from .cli import DamagedFile, read_json


def save_result(result: TrialResult, stem) -> None:
    """``stem.json`` (every field but the policy) and ``stem.policy.npz`` (the best
    policy, :func:`load_policy` reads it), each written atomically."""
    save_policy(result.best_policy, f"{stem}.policy.npz")
    write_json_atomic(f"{stem}.json",
                      {k: v for k, v in vars(result).items() if k != "best_policy"}, indent=None)


def load_result(stem) -> TrialResult:
    """Inverse of :func:`save_result` (a null number is read back as the field's default);
    a damaged or foreign file is a DamagedFile error naming it."""
    path = f"{stem}.json"
    defaults = {f.name: f.default for f in fields(TrialResult) if f.name != "best_policy"}
    record = read_json(path, required=("returns", "phases", "best_return", "test_mean"))
    unknown = sorted(set(record) - set(defaults))
    if unknown:
        raise DamagedFile(f"{path}: unknown field(s) {', '.join(unknown)} (not a trial's result?)")
    record = {k: defaults[k] if v is None else v for k, v in record.items()}
    if len(record["returns"]) != len(record["phases"]):
        raise DamagedFile(f"{path}: {len(record['returns'])} returns but "
                          f"{len(record['phases'])} phases")
    return TrialResult(best_policy=load_policy(f"{stem}.policy.npz"), **record)


def strict_json(obj):
    """``obj`` with every NaN or infinite float replaced by None, so that the file is
    JSON (which has no NaN) and a strict parser reads it."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    return obj


def write_json_atomic(path, obj, indent=2) -> None:
    """``obj`` as strict JSON (NaN written as null) to ``path``, atomically."""
    tmp = f"{path}.tmp"
    with open(tmp, "w") as f:
        json.dump(strict_json(obj), f, indent=indent, allow_nan=False)
    os.replace(tmp, path)


# --- policies in files -----------------------------------------------------------

def policy_arrays(policy: Policy) -> dict:
    """All parameters and the architecture of ``policy`` as plain arrays (``np.savez``-able)."""
    arrays = {f"encoder/{k}": v for k, v in policy.encoder_params.items()}
    arrays.update({f"head/{k}": v for k, v in policy.head_params.items()})
    if not policy.discrete:
        arrays["action_low"], arrays["action_high"] = policy.action_low, policy.action_high
    arrays["architecture"] = np.array(json.dumps(
        {"encoder": _describe(policy.encoder), "head": _describe(policy.head),
         "dtype": str(policy.dtype)}))
    return arrays


def policy_from_arrays(arrays) -> Policy:
    """Inverse of :func:`policy_arrays` (any mapping of names to arrays)."""
    arch = json.loads(str(arrays["architecture"]))
    dtype = arch.get("dtype", "float64")
    enc = {k[8:]: np.array(arrays[k], dtype) for k in arrays if k.startswith("encoder/")}
    head = {k[5:]: np.array(arrays[k], dtype) for k in arrays if k.startswith("head/")}
    low = np.array(arrays["action_low"]) if "action_low" in arrays else None
    high = np.array(arrays["action_high"]) if "action_high" in arrays else None
    return Policy(_build(arch["encoder"]), enc, MLP(**arch["head"]), head, low, high)


def save_policy(policy: Policy, path) -> None:
    """Write ``policy`` to ``path`` (.npz, no pickle), atomically."""
    save_npz_atomic(path, policy_arrays(policy))


def load_policy(path) -> Policy:
    """Read a policy written by :func:`save_policy`; a damaged or foreign file is a
    DamagedFile error naming it."""
    try:
        with np.load(path, allow_pickle=False) as data:
            return policy_from_arrays({k: data[k] for k in data.files})
    except FileNotFoundError:
        raise DamagedFile(f"{path}: no such file") from None
    except Exception as err:   # a truncated zip, a missing array, a foreign architecture
        raise DamagedFile(f"{path}: not a readable policy file ({type(err).__name__}: "
                          f"{err})") from None


def _describe(net):
    if net is None:
        return None
    if isinstance(net, ConvNet):
        return {"conv": net.spec()}
    return dict(sizes=net.sizes, activation=net.activation, layer_norm=net.layer_norm,
                out_activation=net.out_activation, out_init=net.out_init,
                out_layer_norm=net.out_layer_norm)


def _build(spec):
    """Inverse of :func:`_describe`."""
    if spec is None:
        return None
    return ConvNet(**spec["conv"]) if "conv" in spec else MLP(**spec)


def save_npz_atomic(path, arrays: dict) -> None:
    """``np.savez`` to ``path.tmp`` beside it, then ``os.replace``: the file appears whole
    or not at all, with the mode the umask gives every other file of a run."""
    tmp = f"{os.fspath(path)}.tmp"
    try:
        with open(tmp, "wb") as f:
            np.savez(f, **arrays)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
