"""``python -m mini_drlcma``: the main job — DRL → CMA-ES fine-tuning, with a report.

With no arguments: Magman, DDPG for 50 episodes, then CMA-ES with σ₀
calibrated to an initial action-space exploration σ_a0 = 0.5, 1000 episodes
per trial (the paper's budget is 2000: ``--preset paper`` or ``--episodes
2000``), 2 trials on 2 workers. Writes
``episodes.csv``, ``summary.json``, ``config.json``, per trial
``trial_N.json`` and ``trial_N.policy.npz`` (its best policy) and, when
matplotlib is installed, ``learning_curve.png`` to ``--out``.

    python -m mini_drlcma --switch-episode 0        # CMA-ES alone
    python -m mini_drlcma --switch-episode 1000     # DDPG alone
    python -m mini_drlcma --head-layers 1           # CMA-ES on the actor's last layer only
    python -m mini_drlcma --preset released-code    # as the authors' released code does
    python -m mini_drlcma --env CartPole-v1 --algo dqn --episodes 600 --switch-episode 300
    python -m mini_drlcma --env MinAtar/Breakout-v1 --algo dqn   # pixels (pip install '.[minatar]')
    python -m mini_drlcma --env MinAtar/Breakout-v1 --srl reward=1,forward=1,inverse=1
                                  # DQN + SRL objectives ([dB18b]; --preset minatar-srl: all six)
    python -m mini_drlcma --resume runs/default     # continue an interrupted run
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import os
import signal
import sys
import time

import gymnasium as gym
import numpy as np

from . import MAGMAN_ID
from .study.experiment import (BEST_KNOWN_MAGMAN, plot_learning_curve, run_trials,
                               trial_count, trial_files, write_results)
from .variants.additions import with_additions
from .config import FinetuneConfig
from .ddpg import DDPG
from .finetune import make_env
from .policy import split_head
from .study.cli import Parser, at_least, env_id, out_folder, positive, weights
from .study.folders import (RUN_MARKER, another_scripts_run, prepare_out, read_saved_run,
                            report_interrupt, trial_status)
from .study.progress import Progress
from .study.results import load_result, write_json_atomic
from .study.runtime import PRESETS, config_to_json
from .variants.srl import WEIGHTS, with_srl

# The main job's budget (no --preset): half the paper's 2000 episodes, so that it finishes in
# well under a minute on 2 cores (CMA-ES decomposes C first at generation 32, past this budget).
MAIN_JOB_EPISODES = 1000


class _Formatter(argparse.RawDescriptionHelpFormatter, argparse.ArgumentDefaultsHelpFormatter):
    """Keeps the description's layout and shows every option's default."""


def build_parser() -> Parser:
    p = Parser(prog="python -m mini_drlcma", formatter_class=_Formatter,
               description=__doc__.replace("``", ""))
    p.add_argument("--preset", default=None, metavar="NAME",
                   help=f"configuration to start from, one of: {', '.join(PRESETS)} "
                        f"(released-code: what the authors' released code does, Magman only; "
                        f"minatar: the pixel experiment, MinAtar ids only; minatar-srl: it with "
                        f"all six SRL objectives at weight 1). None: minatar for "
                        f"MinAtar ids, otherwise paper with {MAIN_JOB_EPISODES} episodes")
    p.add_argument("--env", type=env_id, default=MAGMAN_ID, help="gymnasium environment id")
    p.add_argument("--algo", choices=["ddpg", "dqn"], default=None,
                   help="DRL algorithm (None: ddpg for Box actions, dqn for Discrete)")
    p.add_argument("--episodes", type=at_least(1), default=None,
                   help=f"episode budget per trial (None: the preset's, 2000 for paper; "
                        f"{MAIN_JOB_EPISODES} without --preset)")
    p.add_argument("--switch-episode", type=at_least(0), default=None,
                   help="DRL episodes before CMA-ES (0: CMA-ES alone; >= --episodes: DRL "
                        "alone; None: the preset's, 50 for paper)")
    p.add_argument("--drl-steps", type=at_least(1), default=None,
                   help="the DRL phase ends after this many env steps at the latest (None: "
                        "the preset's, no limit for paper, 500000 for minatar)")
    p.add_argument("--cmaes-episodes", type=at_least(0), default=None,
                   help="the CMA-ES phase's own episode budget (None: the preset's; paper: "
                        "what --episodes leaves; minatar: 2000)")
    p.add_argument("--cmaes-frames", type=at_least(1), default=None,
                   help="the CMA-ES phase's budget in env steps (frames) instead of episodes "
                        "(not with --cmaes-episodes)")
    p.add_argument("--exploration", type=positive, default=None,
                   help="initial action-space exploration σ_a0 (DDPG) or ε₀ (DQN) that "
                        "CMA-ES's σ₀ is calibrated to (None: the preset's, 0.5)")
    p.add_argument("--sigma0", type=positive, default=None,
                   help="a fixed CMA-ES σ₀ instead of the one calibrated to --exploration "
                        "(not in the paper; the calibration still runs and draws its random "
                        "numbers; CMA-ES alone from zero ignores it)")
    p.add_argument("--rollouts", type=at_least(1), default=1, help="K: episodes per CMA-ES candidate")
    p.add_argument("--head-layers", type=at_least(1), default=None,
                   help="DDPG: CMA-ES tunes only the actor's last N layers (None: all of "
                        "them, as the paper does on Magman)")
    p.add_argument("--sep", action="store_true",
                   help="sep-CMA-ES (diagonal covariance) instead of full CMA-ES (not in the paper)")
    p.add_argument("--srl", type=weights(WEIGHTS, "SRL objective"), default=None,
                   metavar="NAME=W,...",
                   help=f"SRL objectives on the encoder during DQN, MinAtar ids only (names: "
                        f"{', '.join(WEIGHTS)}; w > 0 trains the encoder, w < 0 only the "
                        f"head, a probe; the rest 0, value 1; see mini_drlcma.variants.srl)")
    p.add_argument("--dtype", choices=["float32", "float64"], default="float32",
                   help="training precision of the DRL agent")
    p.add_argument("--trials", type=at_least(1), default=2, help="independent trials (seeds)")
    p.add_argument("--seed", type=at_least(0), default=0, help="seed of the first trial")
    p.add_argument("--workers", type=at_least(1), default=2, help="worker processes")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run the trials on the dask.distributed scheduler at ADDRESS "
                        "(pip install '.[dask]'; its workers need the --out folder)")
    p.add_argument("--test-episodes", type=at_least(1), default=100,
                   help="greedy test episodes of each trial's best policy")
    p.add_argument("--out", type=out_folder, default="runs/default", help="output folder")
    p.add_argument("--resume", type=out_folder, metavar="DIR", default=None,
                   help="continue the run stored in DIR (its finished trials are kept)")
    p.add_argument("--quiet", action="store_true",
                   help="print the table only: no per-episode lines, no progress lines")
    return p


def parse_args(argv=None):
    return build_parser().parse_args(argv)


# The options a resumed run may change: they decide how and where it runs, not its numbers.
RESUMABLE = ("resume", "workers", "dask", "quiet")

def check_flags(args) -> None:
    """What the flags' types cannot check alone, before any work; a ValueError names the
    flag as the user typed it."""
    if args.cmaes_frames is not None and args.cmaes_episodes is not None:
        raise ValueError("--cmaes-frames and --cmaes-episodes: give one CMA-ES budget, not both")
    if args.dask is not None and importlib.util.find_spec("distributed") is None:
        raise ValueError("--dask needs the dask extra: pip install 'mini_drlcma[dask]' "
                         "(from a clone: pip install '.[dask]')")


def check_resume_flags(args) -> None:
    """--resume continues a run as it was configured: a flag that would change its numbers
    is an error, not silently ignored."""
    defaults = vars(build_parser().parse_args([]))
    changed = [f"--{name.replace('_', '-')}" for name, value in vars(args).items()
               if name not in RESUMABLE and value != defaults[name]]
    if changed:
        raise ValueError(f"--resume continues the run with its own configuration: drop "
                         f"{', '.join(changed)} (only --workers, --dask and --quiet may change)")


def config_from_args(args) -> FinetuneConfig:
    """The run's config; raises ValueError/TypeError with a clear message on bad input."""
    check_flags(args)
    algo = args.algo
    if algo is None:
        algo = "dqn" if isinstance(gym.make(args.env).action_space, gym.spaces.Discrete) else "ddpg"
    preset = args.preset or ("minatar" if args.env.startswith("MinAtar/") else "paper")
    if preset not in PRESETS:
        raise ValueError(f"--preset must be one of {', '.join(PRESETS)}, got {preset!r}")
    base = PRESETS[preset]
    if args.preset is None and preset == "paper":     # the main job: the paper's, half its budget
        base = dataclasses.replace(base, episodes=MAIN_JOB_EPISODES)
    if base.env_kwargs and (args.env != MAGMAN_ID or algo != "ddpg"):
        raise ValueError(f"--preset {preset} is for {MAGMAN_ID} with ddpg")
    if preset.startswith("minatar") and not (args.env.startswith("MinAtar/") and algo == "dqn"):
        raise ValueError(f"--preset {preset} is for MinAtar ids (MinAtar/Breakout-v1, ...) "
                         f"with dqn")
    if args.srl is not None and not preset.startswith("minatar"):
        raise ValueError("--srl is for MinAtar ids (MinAtar/Breakout-v1, ...) with dqn")
    layers = len(base.ddpg.hidden) + 1
    if args.head_layers is not None and (algo != "ddpg" or not 1 <= args.head_layers <= layers):
        raise ValueError(f"--head-layers must be 1..{layers} (the actor's layers), and only "
                         f"with --algo ddpg, got {args.head_layers}")
    given = lambda value, default: default if value is None else value  # noqa: E731
    agent = {"dtype": args.dtype}
    if args.drl_steps is not None:
        agent["max_steps"] = args.drl_steps
    cfg = dataclasses.replace(
        base, env_id=args.env, algo=algo, episodes=given(args.episodes, base.episodes),
        switch_episode=given(args.switch_episode, base.switch_episode),
        cmaes_episodes=None if args.cmaes_frames else given(args.cmaes_episodes,
                                                            base.cmaes_episodes),
        cmaes_frames=given(args.cmaes_frames, base.cmaes_frames),
        exploration=given(args.exploration, base.exploration),
        rollouts=args.rollouts, head_layers=args.head_layers, test_episodes=args.test_episodes,
        ddpg=dataclasses.replace(base.ddpg, **agent), dqn=dataclasses.replace(base.dqn, **agent))
    if args.srl is not None:
        cfg = with_srl(cfg, args.srl)
    cfg = with_additions(cfg, sep=args.sep, sigma0=args.sigma0)
    make_env(cfg)  # checks that the algorithm fits the action space
    return cfg


def budget_warnings(cfg: FinetuneConfig) -> list:
    """What a DDPG run's budget leaves out, said before it runs: a DRL phase of random
    warm-up episodes only, or no room for one CMA-ES generation (λ·K episodes) after the
    switch (the run is then DDPG alone)."""
    if cfg.algo != "ddpg":
        return []
    env = make_env(cfg)
    steps, warnings = env.spec.max_episode_steps or 1, []
    if 0 < cfg.switch_episode < cfg.episodes and cfg.switch_episode * steps <= cfg.ddpg.warmup_steps:
        warnings.append(f"--switch-episode {cfg.switch_episode}: every DRL episode before the "
                        f"switch is random warm-up ({cfg.ddpg.warmup_steps} steps), so θ* is "
                        f"the initial actor")
    if cfg.switch_episode >= cfg.episodes or cfg.cmaes_episodes is not None or cfg.cmaes_frames:
        return warnings
    policy = DDPG(env, cfg.ddpg, np.random.default_rng(0)).policy()
    n = (split_head(policy, cfg.head_layers) if cfg.head_layers else policy).head_vector().size
    generation = (cfg.popsize or 4 + int(3 * np.log(n))) * cfg.rollouts      # λ·K
    left = cfg.episodes - max(cfg.switch_episode, 1)   # CMA-ES alone: one calibration episode
    if left < generation:
        warnings.append(f"--episodes {cfg.episodes} leaves {left} episodes after the switch, "
                        f"fewer than one CMA-ES generation (λ·K = {generation}): no CMA-ES "
                        f"runs (give at least {cfg.episodes - left + generation} episodes)")
    return warnings


def describe(cfg: FinetuneConfig) -> str:
    """What will run, e.g. "DDPG(50) -> CMA-ES(sigma_a0 = 0.5)" or "DDPG alone"."""
    drl = cfg.algo.upper() + ("+SRL" if cfg.variant == "srl" else "")
    max_steps = (cfg.ddpg if cfg.algo == "ddpg" else cfg.dqn).max_steps
    if cfg.cmaes_episodes == 0 or (cfg.cmaes_episodes is None
                                   and cfg.switch_episode >= cfg.episodes):
        return f"{drl} alone"
    es = "sep-CMA-ES" if getattr(cfg, "sep", False) else "CMA-ES"
    sigma0 = getattr(cfg, "sigma0", None)
    start = (f"sigma0 = {sigma0}" if sigma0 else
             f"{'sigma_a0' if cfg.algo == 'ddpg' else 'eps0'} = {cfg.exploration}")
    if cfg.switch_episode == 0:
        return f"{es} alone ({start})" if getattr(cfg, "cmaes_alone_start", "initial") == \
            "initial" else f"{es} alone from zero (sigma0 = {cfg.exploration})"
    if cfg.cmaes_episodes is None and cfg.cmaes_frames is None:
        return f"{drl}({cfg.switch_episode}) -> {es}({start})"
    steps = f"{max_steps} steps" if max_steps else f"{cfg.switch_episode} episodes"
    hidden = getattr(cfg, "distill_hidden", None)
    distilled = f" -> distilled head ({hidden})" if hidden else ""
    budget = (f"{cfg.cmaes_frames} frames" if cfg.cmaes_frames
              else f"{cfg.cmaes_episodes} episodes")
    return f"{drl}({steps}){distilled} -> {es}({start}, {budget})"


def print_table(summary, wall, earlier=0.0, notes=()) -> None:
    """The trials' table and the ``notes`` under it; ``wall``: the run's wall time over all
    its sessions, ``earlier`` of it before the last --resume."""
    rows = summary["trials"]
    number = lambda v, width: f"{'-':>{width}}" if v is None else f"{v:>{width}.4f}"  # noqa: E731
    print(f"\n{'trial':>5} {'best training return':>21} {'test mean ± SD':>22} "
          f"{'episodes':>9} {'wall s':>7}")
    for r in rows:
        print(f"{r['trial']:>5} {number(r['best_training_return'], 21)} "
              f"{r['test_mean']:>12.4f} ± {r['test_std']:<7.4f} {r['episodes']:>9} "
              f"{r['wall_seconds']:>7.1f}")
    best = [r["best_training_return"] for r in rows if r["best_training_return"] is not None]
    test = np.array([r["test_mean"] for r in rows])
    print(f"{'mean':>5} {number(np.mean(best) if best else None, 21)} {test.mean():>12.4f} "
          f"{'':>9} {'':>9} (total wall time {wall:.1f} s"
          + (f", {earlier:.1f} s of it before the resume)" if earlier else ")"))
    for note in notes:
        print(note)


def table_notes(cfg: FinetuneConfig, results, rows) -> list:
    """The lines under the table: the warm-up its best training return leaves out, why a
    trial played fewer episodes than the budget, and the best known return on Magman."""
    notes = []
    warmup = sorted({r["warmup_episodes"] for r in rows})
    if warmup != [0]:
        notes.append(f"best training return: the best episode after the warm-up (the first "
                     f"{' or '.join(map(str, warmup))} episodes play random actions)")
    played, generations = {len(r.returns) for r in results}, {len(r.cmaes_frames) for r in results}
    if len(played) == len(generations) == 1 and cfg.cmaes_episodes is None \
            and cfg.cmaes_frames is None and played != {cfg.episodes} and generations != {0}:
        (n,), (g,) = played, generations
        drl = results[0].phases.count("drl")
        per_generation = (n - drl - (drl == 0)) // g     # CMA-ES alone: σ₀'s episode first
        first = f"{drl} {cfg.algo.upper()} episodes" if drl else "1 episode to calibrate σ₀"
        notes.append(f"episodes: {n} of the {cfg.episodes} played, {first}, then {g} whole "
                     f"CMA-ES generations of λ·K = {per_generation} ({g * per_generation}); "
                     f"the {cfg.episodes - n} left could not hold another generation")
    if cfg.env_id == MAGMAN_ID:
        notes.append(f"for reference: the best Magman return known is {BEST_KNOWN_MAGMAN} (a "
                     f"tuned PD controller, de Bruin et al.)")
    return notes


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def main(argv=None) -> int:
    try:
        args = parse_args(argv)
    except SystemExit as stop:      # --help, or a bad flag (its one line already printed)
        return stop.code
    try:
        earlier = 0.0     # wall seconds of the sessions before a --resume
        if args.resume:
            check_resume_flags(args)
            check_flags(args)
            if os.path.exists(os.path.join(args.resume, RUN_MARKER)):
                raise ValueError(another_scripts_run(args.resume))
            if not os.path.exists(os.path.join(args.resume, "config.json")):
                raise ValueError(f"--resume {args.resume}: no config.json there, so no run of "
                                 f"the main job to continue; start one with: python -m "
                                 f"mini_drlcma --out {args.resume}")
            cfg, saved = read_saved_run(args.resume)
            args.out, args.trials, args.seed = args.resume, saved["trials"], saved["seed"]
            earlier = float(saved.get("wall_seconds", 0.0))
            status = [trial_status(args.out, t) for t in range(args.trials)]
            for t in range(args.trials):    # a damaged file: one line naming it, now
                if status[t].endswith(": finished"):
                    load_result(trial_files(args.out, t)["stem"])
        else:
            cfg = config_from_args(args)
        prepare_out(args.out, cfg, resume=bool(args.resume))
    except (ValueError, TypeError, ModuleNotFoundError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    record = {"config": json.loads(config_to_json(cfg)), "trials": args.trials, "seed": args.seed}
    write_json_atomic(os.path.join(args.out, "config.json"), dict(record, wall_seconds=earlier))
    for warning in budget_warnings(cfg):
        print(f"warning: {warning}", file=sys.stderr)
    method = describe(cfg)
    where = f"dask cluster {args.dask}" if args.dask else f"{args.workers} workers"
    budget = (f"{cfg.episodes} episodes x " if cfg.cmaes_episodes is None
              and cfg.cmaes_frames is None else "")
    trials = trial_count(args.trials)
    print(f"{method} on {cfg.env_id}: {budget}{trials}, {where}, output in {args.out}", flush=True)
    if args.resume:
        print("\n".join(status), flush=True)
        if all(s.endswith(": finished") for s in status):
            print(f"the run in {args.out} had finished: nothing to run", flush=True)
    start = time.perf_counter()
    signal.signal(signal.SIGTERM, _interrupt)  # `kill` stops the workers too, as Ctrl-C does
    at_once = args.trials if args.dask else min(args.workers, args.trials)
    progress = Progress("trials", [args.out], args.trials, args.out, at_once, args.quiet)
    try:
        results = run_trials(cfg, args.trials, args.seed, args.workers, args.out,
                             resume=bool(args.resume), quiet=args.quiet, dask_address=args.dask,
                             progress=progress)
    except KeyboardInterrupt:
        elapsed = time.perf_counter() - start
        write_json_atomic(os.path.join(args.out, "config.json"),
                          dict(record, wall_seconds=earlier + elapsed))
        report_interrupt(args.out, args.trials, elapsed)
        return 130
    except (ValueError, RuntimeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    total = earlier + time.perf_counter() - start
    write_json_atomic(os.path.join(args.out, "config.json"), dict(record, wall_seconds=total))
    progress.finish()
    summary = write_results(args.out, cfg, results, args.seed)
    print_table(summary, total, earlier, table_notes(cfg, results, summary["trials"]))
    print(plot_learning_curve(args.out, results, cfg, f"{method} on {cfg.env_id}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
