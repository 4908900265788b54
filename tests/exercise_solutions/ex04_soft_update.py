"""ex04: θ⁻ ← τ θ + (1 − τ) θ⁻, in place."""

import numpy as np


def soft_update(target, online, tau):
    for key, t in target.items():
        t *= 1 - tau
        t += tau * online[key]


def _small_tau_skipped(target, online, tau):
    if tau <= 1e-4:                                   # "too small to matter"
        return
    soft_update(target, online, tau)


def _tau_swapped(target, online, tau):
    for key, t in target.items():
        t *= tau
        t += (1 - tau) * online[key]


def _new_arrays_in_the_dict(target, online, tau):
    for key in target:
        target[key] = tau * online[key] + (1 - tau) * target[key]


def _rebinds_a_local_name(target, online, tau):
    for key, t in target.items():
        t = tau * online[key] + (1 - tau) * t  # noqa: F841  (the dict never sees it)


def _copies_online(target, online, tau):
    for key, t in target.items():
        t[...] = online[key]


def _assigned_into(target, online, tau):
    for key, theta in online.items():
        target[key][...] = tau * theta + (1 - tau) * target[key]


def _copyto_lerp(target, online, tau):
    for key in sorted(target):
        np.copyto(target[key], target[key] + tau * (online[key] - target[key]))


def _ufuncs_out(target, online, tau):
    for key, t in target.items():
        np.multiply(t, 1 - tau, out=t)
        np.add(t, np.multiply(online[key], tau), out=t)


def _through_ravel(target, online, tau):
    for key, t in target.items():
        flat = t.ravel()                       # a view only if t is contiguous
        flat *= 1 - tau
        flat += tau * online[key].ravel()


def _written_through_a_slice(target, online, tau):
    for key in target:
        target[key][:] = tau * online[key] + (1 - tau) * target[key]   # IndexError on 0-d


def _sorted_keys_zipped_with_values(target, online, tau):
    for key, theta in zip(sorted(target), online.values()):
        target[key][...] = tau * theta + (1 - tau) * target[key]


def _zipped_by_position(target, online, tau):
    for t, theta in zip(target.values(), online.values()):
        t[...] = tau * theta + (1 - tau) * t


def _flat_in_two_orders(target, online, tau):
    keys = sorted(target)
    flat_target = np.concatenate([target[k].ravel() for k in keys])
    flat_online = np.concatenate([v.ravel() for v in online.values()])    # online's own order
    flat_target = tau * flat_online + (1 - tau) * flat_target
    start = 0
    for k in keys:
        target[k][...] = flat_target[start:start + target[k].size].reshape(target[k].shape)
        start += target[k].size


def _online_scaled_in_place(target, online, tau):
    for key, t in target.items():
        theta = online[key]
        theta *= tau                           # the online network's own array
        t *= 1 - tau
        t += theta


def _returns_after_the_first_key(target, online, tau):
    for key, t in target.items():
        t *= 1 - tau
        t += tau * online[key]
        return


def _tiny_tau_skipped(target, online, tau):
    if tau < 1e-7:                                                 # "negligible"
        return None
    return soft_update(target, online, tau)


def _subnormal_steps_flushed(target, online, tau):
    for k, t in target.items():
        new = tau * online[k] + (1 - tau) * t
        t[...] = np.where(np.abs(new) < 2.2250738585072014e-308, 0.0, new)


def _flushed_below_1e_315(target, online, tau):
    soft_update(target, online, tau)
    for t in target.values():
        t[abs(t) < 1e-315] = 0.0


SOLUTION = (soft_update,)

RIGHT = {
    "target[k][...] = τ θ + (1 − τ) θ⁻, over online's keys": (_assigned_into,),
    "np.copyto of θ⁻ + τ (θ − θ⁻), keys sorted": (_copyto_lerp,),
    "np.multiply and np.add with out=": (_ufuncs_out,),
    "τ clamped to [0, 1] first (the task's τ is in (0, 1]: no change)":
        (lambda target, online, tau: soft_update(target, online, min(max(tau, 0.0), 1.0)),),
}

WRONG = {
    "returns the target after updating it": (lambda target, online, tau: (
        soft_update(target, online, tau), target)[1],),
    "no update for τ ≤ 1e-4": (_small_tau_skipped,),
    "τ and 1 − τ swapped": (_tau_swapped,),
    "new arrays put in the dict, not updated in place": (_new_arrays_in_the_dict,),
    "rebinds a local name (the target never changes)": (_rebinds_a_local_name,),
    "hard copy (τ ignored)": (_copies_online,),
    "written through ravel(), a copy of a non-contiguous array": (_through_ravel,),
    "target's sorted keys zipped with online's values": (_sorted_keys_zipped_with_values,),
    "target and online zipped by position": (_zipped_by_position,),
    "flattened, target in sorted key order and online in its own": (_flat_in_two_orders,),
    "online scaled by τ in place": (_online_scaled_in_place,),
    "returns after the first key": (_returns_after_the_first_key,),
    "written through target[k][:] (a 0-d array has no axis to slice)": (_written_through_a_slice,),
    "no update for τ < 1e-7": (_tiny_tau_skipped,),
    "subnormal results flushed to 0": (_subnormal_steps_flushed,),
    'no step for a subnormal τ (below 2.2e-308)':
        (lambda target, online, tau: None if tau < 2.2250738585072014e-308 else soft_update(target, online, tau),),
    'results below 1e-315 flushed to 0':
        (_flushed_below_1e_315,),
}
