"""The paper's pixel experiment at classroom scale ([dB20] sec. 5, Table 2) on MinAtar Breakout.

On Atari the paper trains DQN with a policy head right after the
convolution, then a *new* policy head with a hidden layer by KL divergence to
the old one on replay observations (``mini_drlcma.variants.distill``), and CMA-ES tunes
that new head's last layer on the undiscounted return; Table 2 tests the
best policy of each phase on 100 episodes. Here the same on MinAtar Breakout
(10×10×4 binary frames; ``pip install '.[minatar]'``), per seed:

    DQN (MinAtar's settings, pixels.MINATAR) for 0.5M frames     θ*: its best training episode
    → distilled head (128 hidden units), encoder frozen       tested before CMA-ES
    → CMA-ES(ε₀ = 0.5) on its last layer (387 parameters)     2000 episodes, K = 1

and prints a table like Table 2 (test mean ± SD over 100 episodes per seed,
the mean over seeds with its 95 % interval), the distilled head's
agreement with θ*'s head, the change CMA-ES made per seed, and draws the
learning curves (``pixels_breakout.png``; another game with ``--env``, e.g.
``MinAtar/Freeway-v1``: ``pixels_freeway.png``).

    python tutorials/08_pixel_experiment.py                      # 4 seeds, 2 at a time: about 30 min
    python tutorials/08_pixel_experiment.py --replot runs/pixels_breakout   # table again from files
    python tutorials/08_pixel_experiment.py --fast               # a few seconds (the tests)

The main job runs the same configuration: ``python -m mini_drlcma --env
MinAtar/Breakout-v1 --trials 4`` (``--preset minatar``); ``--replot`` reads
either's folder. What it showed here is in docs/results.md, "The pixel experiments".

While it runs it prints a progress line at least every 30 s (``--quiet``: the
tables only); Ctrl-C keeps the finished trials and prints the command that
continues the run, ``--resume DIR``.
"""

import mini_drlcma  # noqa: F401  (first: pins the CPU kernels before NumPy loads)
import os
from dataclasses import replace

import numpy as np

from mini_drlcma.study.experiment import run_trials, study_settings, trial_files, write_results
from mini_drlcma.study.intervals import interval_key, mean_ci
from mini_drlcma.study.results import load_result
from mini_drlcma.study.cli import DamagedFile, Parser, at_least, env_id, out_folder
from mini_drlcma.study.folders import add_run_flags, parse_run_args, refuse_other_run
from mini_drlcma.study.progress import Progress, stop_cleanly
from mini_drlcma.study.runtime import PRESETS

STAGES = (("drl", "DQN, θ* (best training episode)"),
          ("drl final", "DQN, final networks"),
          ("distilled", "distilled head, before CMA-ES"),
          ("final", "DQN -> distilled head -> CMA-ES"),
          ("cmaes mean", "CMA-ES's final mean (not in paper)"))


def parse_args():
    p = Parser(description=__doc__)
    p.add_argument("--env", type=env_id, default="MinAtar/Breakout-v1", help="a MinAtar id")
    p.add_argument("--trials", type=at_least(1), default=4, help="seeds")
    p.add_argument("--workers", type=at_least(1), default=2, help="trials run at the same time")
    p.add_argument("--frames", type=at_least(1), default=500_000, help="DQN frames per seed")
    p.add_argument("--cmaes-episodes", type=at_least(0), default=2000,
                   help="CMA-ES episodes per seed")
    p.add_argument("--out", type=out_folder, default=None,
                   help="output folder (default runs/pixels_breakout; "
                        "runs/tutorials/pixels_fast with --fast)")
    p.add_argument("--replot", metavar="DIR", help="table and figure from DIR's trial files")
    p.add_argument("--fast", action="store_true",
                   help="one seed, 1000 frames, 42 CMA-ES episodes, 5 test episodes: seconds, "
                        "to check the pipeline runs; its numbers compare with nothing")
    add_run_flags(p)
    args = parse_run_args(p)
    args.out = args.out or (os.path.join("runs", "tutorials", "pixels_fast") if args.fast
                            else "runs/pixels_breakout")
    if not args.env.startswith("MinAtar/"):
        p.error(f"--env must be a MinAtar id (MinAtar/Breakout-v1, ...), got {args.env!r}")
    return p, args


def config(args):
    base = PRESETS["minatar"]
    if args.fast:  # one seed: 1000 frames, 42 CMA-ES episodes, 5 test episodes
        args.frames, args.cmaes_episodes, args.trials, args.workers = 1000, 42, 1, 1
        return replace(base, env_id=args.env, cmaes_episodes=42, test_episodes=5,
                       distill_steps=100, dqn=replace(base.dqn, max_steps=1000,
                                                      warmup_steps=500))
    return replace(base, env_id=args.env, cmaes_episodes=args.cmaes_episodes,
                   dqn=replace(base.dqn, max_steps=args.frames))


def test_means(results, stage):
    """(per-seed test means, per-seed SDs) of one stage."""
    if stage == "final":
        return [r.test_mean for r in results], [r.test_std for r in results]
    return [r.stage_tests[stage][0] for r in results], [r.stage_tests[stage][1] for r in results]


def print_table(results, frames, test_episodes):
    print(f"\nTest over {test_episodes} episodes per seed (mean ± SD), {len(results)} seeds; "
          f"DQN {frames:,} frames, CMA-ES {results[0].phases.count('cmaes')} episodes")
    print(f"{'method':<34} {'mean over seeds':>27}   per seed")
    rng = np.random.default_rng(0)
    for stage, name in STAGES:
        if stage != "final" and stage not in results[0].stage_tests:
            continue  # a run from before that stage was tested
        means, sds = test_means(results, stage)
        per_seed = ", ".join(f"{m:.2f} ± {s:.2f}" for m, s in zip(means, sds))
        print(f"{name:<34} {mean_ci(means, 2, False, rng):>27}   {per_seed}")
    gain = np.array(test_means(results, "final")[0]) - np.array(test_means(results, "drl")[0])
    print(f"\nCMA-ES minus DQN θ*, per seed: {', '.join(f'{g:+.2f}' for g in gain)}; "
          f"mean {mean_ci(gain, 2, True, rng)}")
    late = [late_training_return(r, frames, window=min(50_000, frames)) for r in results]
    print(f"DQN training return in its last {min(50_000, frames):,} frames (exploring): "
          f"{', '.join(f'{x:.2f}' for x in late)}; mean {mean_ci(late, 2, False, rng)}")
    print(interval_key([len(results)]))
    agree = [r.distill_agreement for r in results]
    print("distilled head's greedy action = θ*'s on held-out replay observations: "
          + ", ".join(f"{100 * a:.2f} %" for a in agree))
    return agree


def late_training_return(result, frames, window=50_000):
    """Mean training return (ε = 0.1 and parameter noise on) of the DQN episodes that
    ended in the last ``window`` frames: what MinAtar's learning curves plot."""
    ends = np.array(result.drl_frames)
    returns = np.array(result.returns[:len(ends)])
    return float(returns[ends > frames - window].mean())


def running_mean(values, n=100):
    """(index of each window's last entry, mean of the last n values), n at most len(values)."""
    n = min(n, len(values))
    return np.arange(n - 1, len(values)), np.convolve(values, np.ones(n) / n, mode="valid")


def draw(results, out, env_id):
    """Left: DQN's training return (mean of 100 episodes) against frames. Right: the
    CMA-ES phase's returns (mean of 100 episodes), θ*'s test mean dashed."""
    try:
        import matplotlib.pyplot as plt
    except ImportError:
        return "(matplotlib not installed: no figure)"
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    for seed, r in enumerate(results):
        drl = len(r.drl_frames)
        ends, means = running_mean(r.returns[:drl])
        line, = left.plot(np.array(r.drl_frames)[ends], means, lw=1, label=f"seed {seed}")
        right.plot(*running_mean(r.returns[drl:]), lw=1, color=line.get_color())
        right.axhline(r.stage_tests["drl"][0], color=line.get_color(), ls="--", lw=1)
    left.set(xlabel="frames", ylabel="training return (mean of 100 episodes)",
             title="DQN (MinAtar settings)")
    right.set(xlabel="CMA-ES episode", ylabel="return (mean of 100 episodes)",
              title="CMA-ES on the distilled head (dashed: θ* tested)")
    left.legend()
    game = env_id.split("/")[-1].split("-")[0]
    fig.suptitle(f"MinAtar {game}: DQN -> distilled head -> CMA-ES")
    path = os.path.join(out, f"pixels_{game.lower()}.png")
    fig.savefig(path, dpi=120, bbox_inches="tight")
    return f"figure: {path}"


def load(out):
    stems, t = [], 0
    while os.path.exists(trial_files(out, t)["result"]):
        stems.append(trial_files(out, t)["stem"])
        t += 1
    if not stems:
        raise DamagedFile(f"{out}: no trial_0.json there")
    return [load_result(stem) for stem in stems]


def main():
    parser, args = parse_args()
    cfg = config(args)
    if args.replot:
        try:
            args.out, results = args.replot, load(args.replot)
        except DamagedFile as err:
            parser.error(f"--replot: {err}")
    else:
        refuse_other_run(parser, args.out, "tutorial 08", args.fast, args.resume,
                         study_settings({"DQN -> CMA-ES": cfg}, 0), args.flags,
                         (args.trials, "trials"))
        progress = Progress("trials", [args.out], args.trials, args.out,
                            min(args.workers, args.trials), args.quiet)
        results = run_trials(cfg, args.trials, 0, args.workers, args.out, args.resume,
                             quiet=True, progress=progress)
        progress.finish()
        write_results(args.out, cfg, results, 0)
    agree = print_table(results, args.frames, cfg.test_episodes)
    print(draw(results, args.out, args.env))
    # what the tutorial teaches: the new head, with its hidden layer, says what the old one said
    assert min(agree) >= 0.95, "the distilled head should agree with θ*'s on ≥ 95 % of observations"


if __name__ == "__main__":
    stop_cleanly(main)
