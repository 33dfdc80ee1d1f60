"""How long ``biped-pin --help`` and ``import biped_pin`` take, beside a bare interpreter and
``import numpy`` timed in the same run.

Run: ``python benchmarks/bench_startup.py``.

Each figure is the median wall time of a fresh process (``python -c ...`` or ``python -m
biped_pin ...``) over :data:`REPEATS` runs. The package's names are imported on first use
(:mod:`biped_pin._lazy`) and the parser is built without the dynamics, so ``--help`` should stay
near the interpreter plus numpy; the ratios say how near.
"""

from __future__ import annotations

import statistics
import subprocess
import sys
import time

REPEATS = 7
TARGET_HELP_S = 0.5

COMMANDS = {
    "python -c pass (baseline)": [sys.executable, "-c", "pass"],
    "python -c 'import numpy' (baseline)": [sys.executable, "-c", "import numpy"],
    "import biped_pin": [sys.executable, "-c", "import biped_pin"],
    "biped-pin --help": [sys.executable, "-m", "biped_pin", "--help"],
    "biped-pin walk --help": [sys.executable, "-m", "biped_pin", "walk", "--help"],
    "biped-pin optimize --help": [sys.executable, "-m", "biped_pin", "optimize", "--help"],
    "from biped_pin import simulate (loads the dynamics)": [
        sys.executable,
        "-c",
        "from biped_pin import simulate",
    ],
}


def median_seconds(argv: list[str]) -> float:
    """Median wall time of ``argv`` as a fresh process [s]."""
    times = []
    for _ in range(REPEATS):
        start = time.perf_counter()
        subprocess.run(argv, check=True, capture_output=True)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> int:
    results = {name: median_seconds(argv) for name, argv in COMMANDS.items()}
    numpy_s = results["python -c 'import numpy' (baseline)"]
    print(f"{'command':<55} {'median [s]':>10} {'/ numpy':>8}")
    for name, seconds in results.items():
        print(f"{name:<55} {seconds:>10.3f} {seconds / numpy_s:>8.2f}")
    help_s = results["biped-pin --help"]
    verdict = "meets" if help_s <= TARGET_HELP_S else "misses"
    print(f"biped-pin --help {help_s:.3f} s {verdict} the {TARGET_HELP_S} s target")
    return 0


if __name__ == "__main__":
    sys.exit(main())
