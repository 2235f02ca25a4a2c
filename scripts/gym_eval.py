#!/usr/bin/env python3
"""Runs eppo's exported pendulum policy inside gymnasium's Pendulum-v1.

Usage:
    eppo fa --task pendulum --evaluate 50 --runs 1 > out.json
    python3 scripts/gym_eval.py out.json        # or: ... | python3 scripts/gym_eval.py

Needs numpy and gymnasium (pip install gymnasium numpy). The policy is built
from the output's "policy" object alone:

    phi(o) = amplitude * cos(weights @ o + offsets),  o = [cos th, sin th, thdot]
    u      = clip(gain @ phi(o) + bias, -2, 2)

For each start [th, thdot] of the output's "evaluation" the script calls
env.reset(), sets env.unwrapped.state to the start, runs the episode to
gymnasium's time limit (200 steps) and sums the rewards. It prints the mean
and standard deviation of the returns and exits with status 1 if the mean
differs from eppo's mean_return by more than --rtol (relative).

gymnasium hands the agent float32 observations; eppo's policy reads them in
double precision. The comparison therefore builds o from env.unwrapped.state
(the formula of Pendulum-v1's _get_obs without the cast to float32); the
returns on gymnasium's own float32 observations are printed beside it.
"""

import argparse
import json
import sys

import gymnasium as gym
import numpy as np


def load_policy(policy):
    """The deterministic policy u(o) of eppo's "policy" object."""
    features = policy["features"]
    weights = np.asarray(features["weights"], dtype=np.float64)  # D x 3
    offsets = np.asarray(features["offsets"], dtype=np.float64)  # D
    amplitude = float(features["amplitude"])
    gain = np.asarray(policy["mean"]["gain"], dtype=np.float64)  # 1 x D
    bias = np.asarray(policy["mean"]["bias"], dtype=np.float64)  # 1
    if weights.ndim != 2 or weights.shape[1] != 3:
        raise ValueError(f"features.weights must be D x 3, got shape {weights.shape}")
    d = weights.shape[0]
    if offsets.shape != (d,) or gain.shape != (1, d) or bias.shape != (1,):
        raise ValueError("offsets, gain and bias do not match the D rows of weights")

    def act(o):
        phi = amplitude * np.cos(weights @ np.asarray(o, dtype=np.float64) + offsets)
        return np.clip(gain @ phi + bias, -2.0, 2.0)

    return act


def episode(env, act, start, float32_obs):
    """The return of one episode from `start` = [th, thdot]."""
    obs, _ = env.reset()
    env.unwrapped.state = np.array(start, dtype=np.float64)
    total = 0.0
    while True:
        if float32_obs:
            o = env.unwrapped._get_obs()
        else:
            th, thdot = env.unwrapped.state
            o = np.array([np.cos(th), np.sin(th), thdot], dtype=np.float64)
        obs, reward, terminated, truncated, _ = env.step(act(o))
        total += float(reward)
        if terminated or truncated:
            return total


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("path", nargs="?", help="eppo fa's JSON output (default: stdin)")
    ap.add_argument("--rtol", type=float, default=1e-6, help="relative tolerance on the mean (default 1e-6)")
    args = ap.parse_args()
    if args.path:
        with open(args.path, encoding="utf-8") as f:
            out = json.load(f)
    else:
        out = json.load(sys.stdin)
    if "policy" not in out:
        sys.exit("no 'policy' in the output: run eppo fa --task pendulum")
    if "evaluation" not in out:
        sys.exit("no 'evaluation' in the output: run eppo fa --task pendulum --evaluate N")
    act = load_policy(out["policy"])
    ev = out["evaluation"]
    env = gym.make("Pendulum-v1")
    env.reset(seed=0)
    returns = np.array([episode(env, act, s, False) for s in ev["starts"]])
    returns32 = np.array([episode(env, act, s, True) for s in ev["starts"]])
    env.close()

    mean, std = float(returns.mean()), float(returns.std())
    want = float(ev["mean_return"])
    rel = abs(mean - want) / max(abs(want), 1e-300)
    print(f"episodes: {len(returns)}")
    print(f"gymnasium: mean return {mean:.12g}, std {std:.12g}")
    print(f"eppo:      mean return {want:.12g}, std {float(ev['std_return']):.12g}")
    print(f"relative difference of the means: {rel:.3g} (tolerance {args.rtol:g})")
    worst = float(np.max(np.abs(returns - np.asarray(ev["returns"]))))
    print(f"largest difference of one episode's return: {worst:.3g}")
    m32 = float(returns32.mean())
    print(
        f"on gymnasium's float32 observations: mean return {m32:.12g}, std {float(returns32.std()):.12g} "
        f"(relative difference {abs(m32 - want) / max(abs(want), 1e-300):.3g})"
    )
    if not rel <= args.rtol:
        print("the means differ", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
