"""Speed of the paper's Magman DDPG networks: µs per update and per single-observation act.

Actor 2→64→64→4 (tanh out), critic (2+4)→64→64→1, tanh + layer norm, batch 64.
One update = target computation, critic Huber step, actor step through the
critic's input gradient, two Adam steps, soft target updates.

Run:  python tests/benchmarks/bench_mlp.py [--updates 3000]
Compare with the same update in PyTorch (CPU, 1 thread, float64) if torch is
installed: pass --torch.
"""

import argparse
import time

import gymnasium as gym
import numpy as np

import mini_drlcma  # noqa: F401
from mini_drlcma.ddpg import DDPG, DDPGConfig


def bench_ours(updates):
    env = gym.make("mini_drlcma/Magman-v0")
    agent = DDPG(env, DDPGConfig(), np.random.default_rng(0))
    rng = np.random.default_rng(1)
    for _ in range(1000):
        agent.buffer.add(rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 4), -rng.random(),
                         rng.uniform(-1, 1, 2), False)
    for _ in range(100):
        agent.update()
    start = time.perf_counter()
    for _ in range(updates):
        agent.update()
    per_update = (time.perf_counter() - start) / updates * 1e6
    policy, obs = agent.policy(), np.array([0.1, -0.2], dtype=np.float32)
    start = time.perf_counter()
    for _ in range(updates):
        policy.act(obs)
    per_act = (time.perf_counter() - start) / updates * 1e6
    return per_update, per_act


def bench_torch(updates):
    import torch
    from torch import nn
    torch.set_num_threads(1)
    torch.set_default_dtype(torch.float64)

    def mlp(n_in, n_out, out):
        return nn.Sequential(nn.Linear(n_in, 64), nn.LayerNorm(64), nn.Tanh(),
                             nn.Linear(64, 64), nn.LayerNorm(64), nn.Tanh(),
                             nn.Linear(64, n_out), *out)
    actor, critic = mlp(2, 4, [nn.Tanh()]), mlp(6, 1, [])
    actor_t, critic_t = mlp(2, 4, [nn.Tanh()]), mlp(6, 1, [])
    actor_t.load_state_dict(actor.state_dict())
    critic_t.load_state_dict(critic.state_dict())
    a_opt = torch.optim.Adam(actor.parameters(), 1e-4)
    c_opt = torch.optim.Adam(critic.parameters(), 1e-3)
    o, a, r = torch.rand(64, 2), torch.rand(64, 4), torch.rand(64)
    o2, done = torch.rand(64, 2), torch.zeros(64)

    def update():
        with torch.no_grad():
            y = r + (1 - done) * 0.95 * critic_t(torch.cat([o2, actor_t(o2)], 1))[:, 0]
        q = critic(torch.cat([o, a], 1))[:, 0]
        loss = nn.functional.huber_loss(q, y) + 0.01 * sum(
            (p ** 2).sum() for n, p in critic.named_parameters() if n.endswith("weight"))
        c_opt.zero_grad()
        loss.backward()
        for p in critic.parameters():
            nn.utils.clip_grad_norm_([p], 10)
        c_opt.step()
        actor_loss = -critic(torch.cat([o, actor(o)], 1)).mean()
        a_opt.zero_grad()
        actor_loss.backward()
        for p in actor.parameters():
            nn.utils.clip_grad_norm_([p], 10)
        a_opt.step()
        with torch.no_grad():
            for net, tgt in ((actor, actor_t), (critic, critic_t)):
                for p, pt in zip(net.parameters(), tgt.parameters()):
                    pt.mul_(0.999).add_(0.001 * p)
    for _ in range(100):
        update()
    start = time.perf_counter()
    for _ in range(updates):
        update()
    per_update = (time.perf_counter() - start) / updates * 1e6
    x = torch.tensor([[0.1, -0.2]])
    start = time.perf_counter()
    with torch.no_grad():
        for _ in range(updates):
            actor(x).numpy()[0]
    per_act = (time.perf_counter() - start) / updates * 1e6
    return per_update, per_act


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--updates", type=int, default=3000)
    parser.add_argument("--torch", action="store_true")
    args = parser.parse_args()
    up, act = bench_ours(args.updates)
    print(f"mini_drlcma: {up:.0f} µs per DDPG update, {act:.1f} µs per single-observation act")
    if args.torch:
        tup, tact = bench_torch(args.updates)
        print(f"PyTorch:     {tup:.0f} µs per DDPG update, {tact:.1f} µs per single-observation act")
        print(f"ratio: update {tup / up:.2f}x, act {tact / act:.2f}x faster here")
