#!/usr/bin/env python3
"""Independent pure-Python reference for eppo's classic bandit learners.

Seven learners (UCB1, Gaussian Thompson sampling, epsilon-greedy, Exp3,
Tsallis-INF, KL-UCB, softmax) are written here from the original papers'
rules, independently of the Rust code, and run on the Gaussian testbed:
per run, K arm means Q(a) ~ N(0, 1); at each step t = 1..T the learner plays
a_t and receives r_t ~ N(Q(a_t), sigma^2).  Reported, over R runs:

* the mean pseudo-regret C_T = T max Q - sum_t Q(a_t) and its 95% half-width
  1.96 sd / sqrt(R) (sd with R - 1);
* over the last 100 steps, the mean reward and the fraction of runs playing
  the arm of largest Q.

Protocols: ``paper`` (K=20, sigma=0.5, R=400, T=1000) and ``sutton-barto``
(K=10, sigma=1, R=2000, T=1000).  The random streams differ from eppo's, so
the two agree in distribution only.  With ``--eppo BIN`` each learner is also
run as ``BIN regret --learner NAME --protocol P --seed S [options]`` and the
final mean regrets are compared by z = (m_py - m_eppo) / sqrt(h_py^2 +
h_eppo^2) * 1.96; the exit status is 1 if any |z| > 4.

Standard library only.  Runs are spread over all cores (--jobs).

    python3 scripts/reference-bandits.py --protocol paper --seed 1
    python3 scripts/reference-bandits.py --eppo target/release/eppo \\
        --learner all --protocol sutton-barto --seed 1
    python3 scripts/reference-bandits.py --learner exp3 --json
"""

import argparse
import bisect
import itertools
import json
import math
import multiprocessing
import os
import random
import subprocess
import sys
import time

PROTOCOLS = {
    "paper": {"arms": 20, "noise": 0.5, "runs": 400},
    "sutton-barto": {"arms": 10, "noise": 1.0, "runs": 2000},
}
LAST = 100  # steps averaged for the reward and optimal-action summaries


def argmax(values):
    """Index of the first largest value."""
    return values.index(max(values))


def draw(rng, weights):
    """An index drawn with probability proportional to weights."""
    cumulative = list(itertools.accumulate(weights))
    u = rng.random() * cumulative[-1]
    return min(bisect.bisect_right(cumulative, u), len(weights) - 1)


def to_unit(r, bound):
    """A reward mapped from [-bound, bound] to [0, 1], clipped."""
    return min(1.0, max(0.0, (r + bound) / (2.0 * bound)))


# --- learners ---------------------------------------------------------------
# Each plays one run of T steps on arm means q with noise sigma and returns
# the list of arms played and the list of rewards received.


def ucb(q, sigma, horizon, rng, o):
    """UCB1 (Auer, Cesa-Bianchi, Fischer 2002): each arm once, then
    argmax mean_a + c sqrt(ln t / n_a), t the pulls made so far."""
    k, c, gauss = len(q), o.ucb_c, rng.gauss
    inv_sqrt = [0.0] + [1.0 / math.sqrt(n) for n in range(1, horizon + 1)]
    means, counts = [0.0] * k, [0] * k
    arms, rewards = [], []
    for t in range(horizon):
        if t < k:
            a = t
        else:
            bonus = c * math.sqrt(math.log(t))
            a = argmax([m + bonus * inv_sqrt[n]
                        for m, n in zip(means, counts)])
        r = gauss(q[a], sigma)
        counts[a] += 1
        means[a] += (r - means[a]) / counts[a]
        arms.append(a)
        rewards.append(r)
    return arms, rewards


def thompson(q, sigma, horizon, rng, o):
    """Gaussian Thompson sampling with prior N(mu0, sd0^2) and known noise:
    one draw from each arm's posterior, play the largest."""
    k, gauss = len(q), rng.gauss
    prior_prec, noise_prec = 1.0 / o.prior_sd**2, 1.0 / sigma**2
    counts, sums = [0] * k, [0.0] * k
    post_mean, post_sd = [o.prior_mean] * k, [o.prior_sd] * k
    arms, rewards = [], []
    for _ in range(horizon):
        a = argmax([gauss(m, s) for m, s in zip(post_mean, post_sd)])
        r = gauss(q[a], sigma)
        counts[a] += 1
        sums[a] += r
        var = 1.0 / (prior_prec + counts[a] * noise_prec)
        post_mean[a] = var * (o.prior_mean * prior_prec + sums[a] * noise_prec)
        post_sd[a] = math.sqrt(var)
        arms.append(a)
        rewards.append(r)
    return arms, rewards


def epsilon_greedy(q, sigma, horizon, rng, o):
    """Epsilon-greedy (Sutton and Barto 2.2-2.4): a uniform arm with
    probability eps (fixed, or min(1, c/t)), else the largest sample mean,
    ties broken uniformly; estimates start at 0."""
    k, gauss, uniform = len(q), rng.gauss, rng.random
    means, counts = [0.0] * k, [0] * k
    arms, rewards = [], []
    for t in range(1, horizon + 1):
        eps = o.epsilon if o.epsilon_c is None else min(1.0, o.epsilon_c / t)
        if uniform() < eps:
            a = rng.randrange(k)
        else:
            best = max(means)
            if means.count(best) == 1:
                a = means.index(best)
            else:
                a = rng.choice([i for i, m in enumerate(means) if m == best])
        r = gauss(q[a], sigma)
        counts[a] += 1
        means[a] += (r - means[a]) / counts[a]
        arms.append(a)
        rewards.append(r)
    return arms, rewards


def exp3(q, sigma, horizon, rng, o):
    """Exp3 (Auer, Cesa-Bianchi, Freund, Schapire 2002, Corollary 3.2 with
    g = T): p_i = (1 - gamma) w_i / sum w + gamma / K, w_a *= exp(gamma xhat
    / K) with xhat = x / p_a; kept as log-weights."""
    k, gauss, exp = len(q), rng.gauss, math.exp
    gamma = min(1.0, math.sqrt(k * math.log(k) / ((math.e - 1.0) * horizon)))
    log_w = [0.0] * k
    arms, rewards = [], []
    for _ in range(horizon):
        top = max(log_w)
        w = [exp(lw - top) for lw in log_w]
        scale = (1.0 - gamma) / sum(w)
        p = [scale * wi + gamma / k for wi in w]
        a = draw(rng, p)
        r = gauss(q[a], sigma)
        log_w[a] += gamma * (to_unit(r, o.reward_bound) / p[a]) / k
        arms.append(a)
        rewards.append(r)
    return arms, rewards


def tsallis_weights(cum_loss, eta):
    """w_i = 4 / (eta (L_i - x))^2 with x < min L chosen so sum w = 1, by
    Newton's method from x = min L - 2 / eta (where sum w >= 1; f(x) = sum w
    - 1 is increasing and convex, so the iterates decrease to the root)."""
    x = min(cum_loss) - 2.0 / eta
    for _ in range(100):
        w = [4.0 / (eta * (lc - x)) ** 2 for lc in cum_loss]
        excess = sum(w) - 1.0
        if abs(excess) <= 1e-12:
            break
        x -= excess / (eta * sum(wi * math.sqrt(wi) for wi in w))
    return w


def tsallis_inf(q, sigma, horizon, rng, o):
    """Tsallis-INF (Zimmert and Seldin 2021, Algorithm 1, alpha = 1/2,
    eta_t = c / sqrt(t), c = --tsallis-rate) with the reduced-variance estimator
    lhat_i = 1[a = i] (l - B_i) / w_i + B_i, B_i = 1/2 [w_i >= eta_t^2]."""
    k, gauss = len(q), rng.gauss
    cum_loss = [0.0] * k
    arms, rewards = [], []
    for t in range(1, horizon + 1):
        eta = o.tsallis_rate / math.sqrt(t)
        w = tsallis_weights(cum_loss, eta)
        a = draw(rng, w)
        r = gauss(q[a], sigma)
        loss = 1.0 - to_unit(r, o.reward_bound)
        threshold = eta * eta
        b = [0.5 if wi >= threshold else 0.0 for wi in w]
        cum_loss = [lc + bi for lc, bi in zip(cum_loss, b)]
        cum_loss[a] += (loss - b[a]) / w[a]
        arms.append(a)
        rewards.append(r)
    return arms, rewards


def kl_ucb_index(mean, n, budget, sigma):
    """The largest q >= mean with n KL(mean, q) <= budget, KL(m, q) = (m -
    q)^2 / (2 sigma^2), by bisection to 1e-10 (independent of the closed
    form, which it is meant to check)."""
    scale = n / (2.0 * sigma * sigma)  # n KL(mean, v) = scale (v - mean)^2
    step = 1.0
    while scale * step * step <= budget:
        step *= 2.0
    lo, hi = mean, mean + step
    while hi - lo > 1e-10:
        mid = 0.5 * (lo + hi)
        if scale * (mid - mean) ** 2 <= budget:
            lo = mid
        else:
            hi = mid
    return lo


def kl_ucb(q, sigma, horizon, rng, o):
    """KL-UCB for Gaussian rewards with known sigma (Garivier and Cappe
    2011): each arm once, then the largest index within budget ln t + c ln
    ln t, t the pulls made so far (the ln ln t term is 0 if t < 3 or c = 0)."""
    k, c, gauss = len(q), o.kl_c, rng.gauss
    means, counts = [0.0] * k, [0] * k
    arms, rewards = [], []
    for t in range(horizon):
        if t < k:
            a = t
        else:
            budget = math.log(t)
            if c != 0.0 and t >= 3:
                budget += c * math.log(math.log(t))
            a = argmax([kl_ucb_index(m, n, budget, sigma)
                        for m, n in zip(means, counts)])
        r = gauss(q[a], sigma)
        counts[a] += 1
        means[a] += (r - means[a]) / counts[a]
        arms.append(a)
        rewards.append(r)
    return arms, rewards


def softmax(q, sigma, horizon, rng, o):
    """Boltzmann exploration: p_a proportional to exp(mean_a / tau) on
    sample means (0 for unpulled arms)."""
    k, gauss, exp = len(q), rng.gauss, math.exp
    inv_tau = 1.0 / o.tau
    means, counts = [0.0] * k, [0] * k
    arms, rewards = [], []
    for _ in range(horizon):
        top = max(means)
        a = draw(rng, [exp((m - top) * inv_tau) for m in means])
        r = gauss(q[a], sigma)
        counts[a] += 1
        means[a] += (r - means[a]) / counts[a]
        arms.append(a)
        rewards.append(r)
    return arms, rewards


# name -> (rule, its option flags, passed on to eppo when given)
LEARNERS = {
    "ucb": (ucb, ["ucb_c"]),
    "thompson": (thompson, ["prior_mean", "prior_sd"]),
    "epsilon-greedy": (epsilon_greedy, ["epsilon", "epsilon_c"]),
    "exp3": (exp3, ["reward_bound"]),
    "tsallis-inf": (tsallis_inf, ["reward_bound", "tsallis_rate"]),
    "kl-ucb": (kl_ucb, ["kl_c"]),
    "softmax": (softmax, ["tau"]),
}
DEFAULTS = {"ucb_c": math.sqrt(2.0), "prior_mean": 0.0, "prior_sd": 1.0,
            "epsilon": 0.1, "epsilon_c": None, "reward_bound": 4.0,
            "tsallis_rate": 4.0, "kl_c": 0.0, "tau": 0.1}


# --- experiment -------------------------------------------------------------


def one_run(job):
    """(C_T, last-100 mean reward, last-100 optimal fraction) of one run."""
    name, run, o = job
    rng = random.Random(f"{o.seed}:{run}")  # same arm means for every learner
    q = [rng.gauss(0.0, 1.0) for _ in range(o.arms)]
    arms, rewards = LEARNERS[name][0](q, o.noise, o.horizon, rng, o)
    best = argmax(q)
    regret = o.horizon * q[best] - sum(q[a] for a in arms)
    last = min(LAST, o.horizon)
    tail = arms[-last:]
    return regret, sum(rewards[-last:]) / last, tail.count(best) / last


def run_python(name, o, pool):
    """Summary of the Python learner over o.runs runs."""
    results = pool.map(one_run, [(name, i, o) for i in range(o.runs)],
                       chunksize=max(1, o.runs // (8 * o.jobs)))
    regrets = [r[0] for r in results]
    mean = sum(regrets) / len(regrets)
    sd = math.sqrt(sum((x - mean) ** 2 for x in regrets)
                   / (len(regrets) - 1)) if len(regrets) > 1 else 0.0
    return {"mean": mean, "ci95": 1.96 * sd / math.sqrt(len(regrets)),
            "reward": sum(r[1] for r in results) / len(results),
            "optimal": sum(r[2] for r in results) / len(results)}


def run_eppo(name, o, given):
    """Summary of `eppo regret` for the same learner and options."""
    cmd = [o.eppo, "regret", "--learner", name, "--protocol", o.protocol,
           "--seed", str(o.seed)]
    for flag in ["runs", "horizon", "arms", "noise"] + LEARNERS[name][1]:
        if flag in given:
            cmd += ["--" + flag.replace("_", "-"), str(getattr(o, flag))]
    out = json.loads(subprocess.run(cmd, check=True, capture_output=True,
                                    text=True).stdout)
    for key in ("runs", "arms", "noise"):
        if out[key] != getattr(o, key):
            sys.exit(f"eppo {name}: {key} = {out[key]}, expected "
                     f"{getattr(o, key)}")
    if len(out["mean"]) != o.horizon:
        sys.exit(f"eppo {name}: {len(out['mean'])} steps, "
                 f"expected {o.horizon}")
    last = min(LAST, o.horizon)
    return {"mean": out["mean"][-1], "ci95": out["ci95"][-1],
            "reward": sum(out["average_reward"][-last:]) / last,
            "optimal": sum(out["optimal_action"][-last:]) / last,
            "learner": out.get("learner")}


def parse_args():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--learner", default="all",
                   choices=["all"] + list(LEARNERS))
    p.add_argument("--protocol", default="paper", choices=list(PROTOCOLS))
    p.add_argument("--runs", type=int)
    p.add_argument("--horizon", type=int)
    p.add_argument("--arms", type=int)
    p.add_argument("--noise", type=float)
    p.add_argument("--seed", type=int)
    p.add_argument("--ucb-c", type=float)
    p.add_argument("--prior-mean", type=float)
    p.add_argument("--prior-sd", type=float)
    p.add_argument("--epsilon", type=float)
    p.add_argument("--epsilon-c", type=float)
    p.add_argument("--reward-bound", type=float)
    p.add_argument("--tsallis-rate", type=float)
    p.add_argument("--kl-c", type=float)
    p.add_argument("--tau", type=float)
    p.add_argument("--eppo", metavar="BIN",
                   help="also run BIN regret and compare")
    p.add_argument("--json", action="store_true",
                   help="one JSON object per learner per line")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                   help="worker processes [default: all cores]")
    o = p.parse_args()
    given = {k for k, v in vars(o).items() if v is not None}
    protocol = dict(PROTOCOLS[o.protocol], horizon=1000)
    for key, value in list(protocol.items()) + list(DEFAULTS.items()):
        if getattr(o, key) is None:
            setattr(o, key, value)
    if o.seed is None:
        o.seed = random.SystemRandom().randrange(2**32)
    if o.arms < 2 or o.runs < 1 or o.horizon < 1:
        p.error("need --arms >= 2, --runs >= 1, --horizon >= 1")
    return o, given


def main():
    o, given = parse_args()
    names = list(LEARNERS) if o.learner == "all" else [o.learner]
    if not o.json:
        print(f"# protocol {o.protocol}: K={o.arms} sigma={o.noise} "
              f"R={o.runs} T={o.horizon} seed={o.seed}; reward/optimal "
              f"averaged over the last {min(LAST, o.horizon)} steps")
        head = (f"{'learner':<15}{'protocol':<14}{'python C_T':>18}")
        if o.eppo:
            head += f"{'eppo C_T':>18}{'z':>7}"
        head += f"{'reward py':>11}{'optimal py':>11}"
        if o.eppo:
            head += f"{'reward eppo':>12}{'optimal eppo':>13}"
        print(head + f"{'secs':>7}")
    failed = False
    with multiprocessing.Pool(o.jobs) as pool:
        for name in names:
            start = time.monotonic()
            py = run_python(name, o, pool)
            secs = time.monotonic() - start
            row = {"learner": name, "protocol": o.protocol, "arms": o.arms,
                   "noise": o.noise, "runs": o.runs, "horizon": o.horizon,
                   "seed": o.seed,
                   "options": {k: getattr(o, k) for k in LEARNERS[name][1]},
                   "python": py, "seconds": round(secs, 2)}
            if o.eppo:
                ep = run_eppo(name, o, given)
                z = 1.96 * (py["mean"] - ep["mean"]) / math.sqrt(
                    py["ci95"] ** 2 + ep["ci95"] ** 2)
                failed |= abs(z) > 4.0
                row.update(eppo=ep, z=z)
            if o.json:
                print(json.dumps(row), flush=True)
                continue
            line = (f"{name:<15}{o.protocol:<14}"
                    f"{py['mean']:>10.2f} ± {py['ci95']:<5.2f}")
            if o.eppo:
                line += (f"{ep['mean']:>10.2f} ± {ep['ci95']:<5.2f}"
                         f"{z:>+7.2f}")
            line += f"{py['reward']:>11.3f}{py['optimal']:>11.3f}"
            if o.eppo:
                line += f"{ep['reward']:>12.3f}{ep['optimal']:>13.3f}"
            print(line + f"{secs:>7.1f}", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
