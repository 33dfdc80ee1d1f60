"""Example 10: a gait library for the 3-link biped, and a walk that speeds up through it.

Run: ``python examples/10_speed_change.py``. Three optimal gaits (0.45, 0.50 and 0.55 m/s) are
designed by continuation in speed and verified by simulation in parallel; the robot then walks
5 steps at 0.45 m/s and switches to the 0.55 m/s gait, settling on its speed. The library goes
to ``example_output/library.json``, the figures to ``example_output/library.png`` and
``example_output/speed_change.png``.
"""

import os
from pathlib import Path

from matplotlib.figure import Figure

import biped_pin
from biped_pin.views.plots import plot_speed_change, save_library_figure


def main() -> None:
    out = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
    out.mkdir(parents=True, exist_ok=True)
    biped = biped_pin.ThreeLinkBiped()

    # (i) the library: each gait optimized from its neighbour's, each verified by a 10-step walk
    library = biped_pin.build_library(biped, [0.45, 0.50, 0.55], steps=10)
    print(library.summary())
    print("wrote", biped_pin.save_library(library, out / "library.json"))
    print("wrote", save_library_figure(out, library))

    # (ii) speeding up: 5 steps on the 0.45 m/s gait, then 25 on the 0.55 m/s one
    walk = biped_pin.walk_speed_schedule(biped, library, [(0.45, 5), (0.55, 25)])
    speeds = walk.step_speeds
    print(f"speed change: {walk.status.value}; {walk.message}")
    print(f"  first steps {speeds[:5].mean():.4f} m/s, last 3 steps {speeds[-3:].mean():.4f} m/s")
    fig = Figure(figsize=(7.0, 4.0))
    plot_speed_change(fig.subplots(), walk)
    fig.tight_layout()
    fig.savefig(out / "speed_change.png", dpi=150)
    print("wrote", out / "speed_change.png")


if __name__ == "__main__":  # the verification's worker processes import this file
    main()
