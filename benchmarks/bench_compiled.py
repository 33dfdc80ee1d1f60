"""The compiled backend beside the reference backend and the sympy baseline, in one run.

Run: ``python benchmarks/bench_compiled.py`` (add ``--cold`` to also time a cold compile into an
empty numba cache, about 1.5 min).

- walks: the shipped gaits' 10-step walks (DOP853, rtol 1e-9, atol 1e-10, foot guard) with
  ``backend="pinocchio"`` and ``backend="numba"``, and the 3-link one also with the baseline of
  ``bench_walk.py`` (lambdified sympy model + ``solve_ivp``); the final states are compared.
- the Poincare analysis (default settings) on both backends.
- 1000 walks of 10 steps from kicked starts: ``simulate_batch`` on the compiled backend in two
  threads, against the reference backend's time per walk (measured on 20 of the walks).
- the start-up of a process that walks on the compiled backend with a warm disk cache.

Ratios are the slower path's time over the compiled backend's, measured here side by side.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

from bench_walk import baseline_walk

import biped_pin
from biped_pin.walking.batch import simulate_batch

from symbolic_reference import derive

STEPS = 10
BATCH = 1000
REFERENCE_SAMPLE = 20  # reference walks timed for the batch comparison
TARGET_WALK_RATIO = 20.0
TARGET_BASELINE_RATIO = 100.0
TARGET_POINCARE_RATIO = 10.0
TARGET_BATCH_S = 1.0
TARGET_CACHED_START_S = 1.0
_STARTUP = (
    "import time; t = time.perf_counter(); import biped_pin as b; r = b.ThreeLinkBiped(); "
    "g = b.default_gait(); c = b.FeedbackLinearization(r, g); "
    "o = b.ZeroDynamics(r, g).periodic_orbit(); x = g.state(g.theta_plus, o.dtheta_plus); "
    "t1 = time.perf_counter(); b.simulate(r, c, x, 1, backend='numba'); "
    "print(time.perf_counter() - t1)"
)


def _best(fn, repeat: int) -> float:
    return min(timeit.repeat(fn, number=1, repeat=repeat))


def _setup(biped, gait):
    controller = biped_pin.FeedbackLinearization(biped, gait)
    orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
    return controller, gait.state(gait.theta_plus, orbit.dtheta_plus)


def _startup(cache_dir: str | None) -> float:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    out = subprocess.run(
        [sys.executable, "-c", _STARTUP], capture_output=True, text=True, env=env, check=True
    )
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    cold = "--cold" in sys.argv[1:]
    three = biped_pin.ThreeLinkBiped()
    gait = biped_pin.default_gait()
    controller, x0 = _setup(three, gait)
    biped_pin.simulate(three, controller, x0, 1, backend="numba")  # compile or load
    ok = True

    print(f"{STEPS}-step walks (rtol 1e-9, atol 1e-10), best of several runs")
    sym = derive()
    rows = []
    for name, biped, g in (
        ("3-link", three, gait),
        ("RABBIT", biped_pin.rabbit(), biped_pin.rabbit_gait()),
    ):
        ctl, start = _setup(biped, g)
        ref = biped_pin.simulate(biped, ctl, start, STEPS)
        fast = biped_pin.simulate(biped, ctl, start, STEPS, backend="numba")
        diff = float(np.abs(ref.steps[-1].x_plus - fast.steps[-1].x_plus).max())
        t_ref = _best(lambda b=biped, c=ctl, s=start: biped_pin.simulate(b, c, s, STEPS), 5)
        t_fast = _best(
            lambda b=biped, c=ctl, s=start: biped_pin.simulate(b, c, s, STEPS, backend="numba"),
            20,
        )
        rows.append((name, t_ref, t_fast, diff))
        print(
            f"  {name:7s} pinocchio {t_ref * 1e3:8.1f} ms   numba {t_fast * 1e3:7.2f} ms   "
            f"ratio {t_ref / t_fast:5.1f}x   final states differ by {diff:.1e}"
        )
        ok &= t_ref / t_fast >= TARGET_WALK_RATIO
    opts = biped_pin.SimulationOptions()
    t_base = _best(lambda: baseline_walk(sym, gait, controller, x0, opts.rtol, opts.atol), 2)
    ratio = t_base / rows[0][2]
    print(
        f"  3-link  sympy + solve_ivp baseline {t_base * 1e3:8.1f} ms: numba is {ratio:.0f}x "
        f"faster (target >= {TARGET_BASELINE_RATIO:.0f}x)"
    )
    print(f"  target: numba >= {TARGET_WALK_RATIO:.0f}x the pinocchio backend on each robot")
    ok &= ratio >= TARGET_BASELINE_RATIO

    t_p = _best(lambda: biped_pin.poincare_analysis(three, controller), 3)
    t_pn = _best(lambda: biped_pin.poincare_analysis(three, controller, backend="numba"), 5)
    res = biped_pin.poincare_analysis(three, controller, backend="numba")
    print(
        f"Poincare analysis (3-link): pinocchio {t_p:.3f} s, numba {t_pn * 1e3:.1f} ms, ratio "
        f"{t_p / t_pn:.1f}x (target >= {TARGET_POINCARE_RATIO:.0f}x); |lambda| "
        f"{np.array2string(np.abs(res.eigenvalues), precision=3)}"
    )
    ok &= t_p / t_pn >= TARGET_POINCARE_RATIO

    rng = np.random.default_rng(0)
    kicks = np.c_[np.zeros((BATCH, 3)), rng.normal(0.0, 0.1, (BATCH, 3))]
    starts = x0 + kicks
    simulate_batch(three, controller, starts[:4], STEPS, threads=2)
    t_batch = _best(lambda: simulate_batch(three, controller, starts, STEPS, threads=2), 3)
    t0 = time.perf_counter()
    for s in starts[:REFERENCE_SAMPLE]:
        biped_pin.simulate(three, controller, s, STEPS, record="touchdowns")
    per_walk = (time.perf_counter() - t0) / REFERENCE_SAMPLE
    batch = simulate_batch(three, controller, starts, STEPS, threads=2)
    print(
        f"{BATCH} walks x {STEPS} steps (3-link, kicked starts): numba batch, 2 threads, "
        f"{t_batch:.3f} s (target <= {TARGET_BATCH_S:g} s); pinocchio {per_walk * 1e3:.0f} ms "
        f"a walk, {per_walk * BATCH:.0f} s for all, one core ({per_walk * BATCH / t_batch:.0f}x); "
        f"{int(batch.completed.sum())} of {BATCH} completed"
    )
    ok &= t_batch <= TARGET_BATCH_S

    t_start = _startup(None)
    print(
        f"start-up with a warm cache: first compiled walk {t_start:.2f} s after loading "
        f"(target <= {TARGET_CACHED_START_S:g} s)"
    )
    ok &= t_start <= TARGET_CACHED_START_S
    if cold:
        with tempfile.TemporaryDirectory() as empty:
            print(f"cold compile into an empty cache: {_startup(empty):.1f} s")
    print(f"targets: {'all met' if ok else 'NOT all met'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
