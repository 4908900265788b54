"""ex04: θ⁻ ← τ θ + (1 − τ) θ⁻, in place."""


def soft_update(target, online, tau):
    for key, t in target.items():
        t *= 1 - tau
        t += tau * online[key]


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


SOLUTION = (soft_update,)

WRONG = {
    "τ and 1 − τ swapped": (_tau_swapped,),
    "new arrays put in the dict, not updated in place": (_new_arrays_in_the_dict,),
    "rebinds a local name (the target never changes)": (_rebinds_a_local_name,),
    "hard copy (τ ignored)": (_copies_online,),
}
