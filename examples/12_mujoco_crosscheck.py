"""Example 12: sim-to-sim. The shipped gait in MuJoCo, soft frictional contact, from the same URDF.

Run: ``python examples/12_mujoco_crosscheck.py`` (needs ``pip install 'biped-pin[mujoco]'``).
Writes ``crosscheck.png`` and the side-by-side replay ``crosscheck.html`` (with ``rigid.html``
and ``mujoco.html``) into ``example_output/`` (``BIPED_PIN_EXAMPLE_OUT`` overrides the folder).

The MuJoCo model is generated from the robot's URDF and description and checked against the
package's Pinocchio model; the package's controller runs at every physics tick on the state read
in the package's coordinates. A short sweep keeps the example quick; ``biped-pin crosscheck``
runs the full one (10 steps at 0.002, 0.005 and 0.02 s).
"""

import os
from pathlib import Path

import biped_pin
from biped_pin.mujoco import (
    MujocoBiped,
    MujocoOptions,
    crosscheck,
    export_crosscheck_html,
    mujoco_walk,
    plot_crosscheck,
)

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example_output"))
OUT.mkdir(parents=True, exist_ok=True)

biped = biped_pin.ThreeLinkBiped()
controller = biped_pin.FeedbackLinearization(biped, biped_pin.default_gait())

# The model: floating planar base, the URDF's inertials, a 2 mm sphere at each foot point.
model = MujocoBiped(biped)
print(model.check.summary())

# The sweep: a stiff contact (time constant 2 ms) and MuJoCo's default (20 ms), 3 steps each,
# against the rigid prediction. Straight legs cannot clear the ground where they cross, so the
# swing foot does not collide for s in [0.4, 0.6] (the retraction band, on by default for robots
# without knees).
check = crosscheck(biped, controller, (0.002, 0.02), steps=3)
print(check.points[0].walk.summary())  # the stiff contact's walk, step by step
print(check.table())
print(check.steps_table())
print("wrote", plot_crosscheck(check, OUT / "crosscheck.png"))
for name, path in export_crosscheck_html(biped, controller, check, OUT).items():
    print(f"wrote {name}: {path}")

# A gait that must fail: the report's (its controller values, 10 times the motors' torque).
report = biped_pin.report_walk(biped, steps=1)
failed = mujoco_walk(
    biped, report.controller, report.x_plus, steps=10, options=MujocoOptions(retraction_band=None)
)
print(f"the report's gait in MuJoCo: {failed.message}; peak torque {failed.peak_torque:.0f} N m")
