"""The PyTorch and Stable-Baselines3 references of the speed benchmarks.

Run by ``bench_mlp.py --torch-python PY`` and ``bench_agents.py speed
--torch-python PY`` with an interpreter that has torch (and SB3) installed,
in a venv of its own: neither is a dependency of mini_drlcma. Prints one
JSON line.

The DDPG update is written as a competent PyTorch user would: one thread,
``Adam(foreach=True)``, per-tensor clipping through ``torch._foreach_norm``,
soft targets by ``torch._foreach_lerp_``, the minibatch drawn by indexing
tensors; no Python loop over parameters.

    python torch_reference.py update --dtype float32 --updates 3000
    python torch_reference.py sb3 --steps 5000
    python torch_reference.py minatar --dtype float32 --updates 2000

The MinAtar DQN update (``minatar``, for ``bench_conv.py``) likewise: the replay
frames stored as a bool tensor in PyTorch's (N, C, H, W) layout, one
``RMSprop(centered=True, foreach=True)`` over all parameters, per-tensor clipping
as above, the policy head's cross-entropy on detached features.
"""

import argparse
import json
import time

import numpy as np
import torch
from torch import nn

torch.set_num_threads(1)


def mlp(n_in, n_out, out_tanh):
    """2×64 tanh with layer norm, as the paper's Magman networks."""
    layers = [nn.Linear(n_in, 64), nn.LayerNorm(64), nn.Tanh(),
              nn.Linear(64, 64), nn.LayerNorm(64), nn.Tanh(), nn.Linear(64, n_out)]
    return nn.Sequential(*layers, *([nn.Tanh()] if out_tanh else []))


def clip_per_tensor(params, max_norm=10.0):
    grads = [p.grad for p in params]
    norms = torch.stack(torch._foreach_norm(grads))
    torch._foreach_mul_(grads, (max_norm / (norms + 1e-6)).clamp(max=1.0).unbind())


def bench_update(dtype, updates):
    torch.set_default_dtype(getattr(torch, dtype))
    torch.manual_seed(0)
    actor, critic = mlp(2, 4, True), mlp(6, 1, False)
    actor_t, critic_t = mlp(2, 4, True), mlp(6, 1, False)
    actor_t.load_state_dict(actor.state_dict())
    critic_t.load_state_dict(critic.state_dict())
    a_params, c_params = list(actor.parameters()), list(critic.parameters())
    at_params, ct_params = list(actor_t.parameters()), list(critic_t.parameters())
    c_weights = [p for n, p in critic.named_parameters() if n.endswith("weight") and p.ndim == 2]
    a_opt = torch.optim.Adam(a_params, 1e-4, foreach=True)
    c_opt = torch.optim.Adam(c_params, 1e-3, foreach=True)
    n = 1000
    obs, act = torch.rand(n, 2) * 2 - 1, torch.rand(n, 4) * 2 - 1
    rew, next_obs, term = -torch.rand(n), torch.rand(n, 2) * 2 - 1, torch.zeros(n)

    def update():
        idx = torch.randint(0, n, (64,))
        o, a, r, o2, d = obs[idx], act[idx], rew[idx], next_obs[idx], term[idx]
        with torch.no_grad():
            y = r + (1 - d) * 0.95 * critic_t(torch.cat([o2, actor_t(o2)], 1))[:, 0]
        q = critic(torch.cat([o, a], 1))[:, 0]
        loss = nn.functional.huber_loss(q, y) + 1e-4 * sum(w.square().sum() for w in c_weights)
        c_opt.zero_grad()
        loss.backward()
        clip_per_tensor(c_params)
        c_opt.step()
        actor_loss = -critic(torch.cat([o, actor(o)], 1)).mean()
        a_opt.zero_grad()
        actor_loss.backward()
        clip_per_tensor(a_params)
        a_opt.step()
        with torch.no_grad():
            torch._foreach_lerp_(at_params, a_params, 0.001)
            torch._foreach_lerp_(ct_params, c_params, 0.001)

    for _ in range(200):
        update()
    start = time.perf_counter()
    for _ in range(updates):
        update()
    per_update = (time.perf_counter() - start) / updates * 1e6
    x = np.array([0.1, -0.2], dtype=dtype)
    mid, half = np.zeros(4, dtype), np.ones(4, dtype)
    start = time.perf_counter()
    with torch.no_grad():
        for _ in range(updates):
            mid + half * actor(torch.from_numpy(x)[None]).numpy()[0]
    per_act = (time.perf_counter() - start) / updates * 1e6
    return {"update_us": per_update, "act_us": per_act}


def bench_sb3(steps):
    """SB3's DDPG on Pendulum-v1: 64×64 networks, batch 64, one update per step after
    1,000 random steps; env steps per second over the ``steps`` after those 1,000."""
    import gymnasium as gym
    from stable_baselines3 import DDPG
    from stable_baselines3.common.callbacks import BaseCallback

    class Clock(BaseCallback):
        def _on_step(self):
            if self.num_timesteps == 1000:
                self.start = time.perf_counter()
            return True

    model = DDPG("MlpPolicy", gym.make("Pendulum-v1"), learning_starts=1000, batch_size=64,
                 train_freq=1, gradient_steps=1, policy_kwargs={"net_arch": [64, 64]},
                 device="cpu", seed=0)
    clock = Clock()
    model.learn(1000 + steps, callback=clock)
    return {"sb3_steps_per_s": steps / (time.perf_counter() - clock.start)}


def bench_minatar_update(dtype, updates):
    """mini_drlcma's DQN update with pixels.MINATAR's network, batch 32: conv 3×3×16 → the
    Q head (dense 128, ReLU, 3 outputs) and the linear policy head on the conv output."""
    torch.set_default_dtype(getattr(torch, dtype))
    torch.manual_seed(0)

    def parts():
        enc = nn.Sequential(nn.Conv2d(4, 16, 3), nn.ReLU(), nn.Flatten())
        return enc, nn.Sequential(nn.Linear(1024, 128), nn.ReLU(), nn.Linear(128, 3)), \
            nn.Linear(1024, 3)

    enc, q_head, pi_head = parts()
    enc_t, q_t, pi_t = parts()
    for net, target in ((enc, enc_t), (q_head, q_t), (pi_head, pi_t)):
        target.load_state_dict(net.state_dict())
    params = [*enc.parameters(), *q_head.parameters(), *pi_head.parameters()]
    opt = torch.optim.RMSprop(params, lr=2.5e-4, alpha=0.95, eps=0.01, centered=True,
                              foreach=True)
    n, gen = 10_000, torch.Generator().manual_seed(1)
    obs = torch.rand(n, 4, 10, 10, generator=gen) < 0.05
    next_obs = torch.rand(n, 4, 10, 10, generator=gen) < 0.05
    act, rew = torch.randint(0, 3, (n,), generator=gen), torch.rand(n, generator=gen)
    term = (torch.rand(n, generator=gen) < 0.02).to(torch.get_default_dtype())

    def update():
        idx = torch.randint(0, n, (32,))
        o, o2 = obs[idx].to(torch.get_default_dtype()), next_obs[idx].to(torch.get_default_dtype())
        a, r, d = act[idx], rew[idx], term[idx]
        with torch.no_grad():
            feat2 = enc_t(o2)
            chosen = pi_t(feat2).argmax(1, keepdim=True)
            y = r + (1 - d) * 0.99 * q_t(feat2).gather(1, chosen)[:, 0]
        feat = enc(o)
        q = q_head(feat)
        td = nn.functional.huber_loss(q.gather(1, a[:, None])[:, 0], y)
        ce = nn.functional.cross_entropy(pi_head(feat.detach()), q.detach().argmax(1))
        opt.zero_grad()
        (td + ce).backward()
        clip_per_tensor(params)
        opt.step()

    for _ in range(100):
        update()
    start = time.perf_counter()
    for _ in range(updates):
        update()
    return {"update_us": (time.perf_counter() - start) / updates * 1e6}


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("what", choices=["update", "sb3", "minatar"])
    p.add_argument("--dtype", default="float32", choices=["float32", "float64"])
    p.add_argument("--updates", type=int, default=3000)
    p.add_argument("--steps", type=int, default=5000)
    a = p.parse_args()
    if a.what == "minatar":
        print(json.dumps(bench_minatar_update(a.dtype, a.updates)))
    else:
        print(json.dumps(bench_update(a.dtype, a.updates) if a.what == "update"
                         else bench_sb3(a.steps)))
