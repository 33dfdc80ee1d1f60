"""Example 8: bring your own biped: a URDF as robots ship it and a TOML description beside it.

Run: ``python examples/08_your_robot.py``. The script writes RABBIT's URDF and description into
an output folder as a user would have them (rooted at the torso, ``continuous`` joints, no foot
frames), loads them with ``biped_pin.load_robot``, checks the model, writes a web page of the
robot in a posture, and designs a verified gait for it. Replace the two files by your own
robot's.
"""

import os
from pathlib import Path

import numpy as np

import biped_pin
from biped_pin.views.visualization import VisualizationError, export_pose_html, save_screenshot

out = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example-out"))
out.mkdir(parents=True, exist_ok=True)

# 1. A robot's files. Here: RABBIT from its published parameters. The description says what a
#    URDF does not: the legs (for the leg swap), each foot's contact point, the motors, the torso
#    link and the phase variable. Print it to see the format.
urdf, toml = biped_pin.write_robot(
    out, "my_biped", biped_pin.rabbit_urdf(), biped_pin.rabbit_description()
)
print(toml.read_text(encoding="utf-8"))

# 2. Load it. The package adds the planar floating base (x, z, pitch) and holds the first leg's
#    foot on the ground: the stance-phase model.
robot = biped_pin.load_robot(urdf, toml)
print(robot.summary())
print("coordinates:", robot.coordinate_names, "[rad]")

# 3. A posture from the URDF alone: torso upright, legs straight down, then a stride of 0.25 rad
#    and a bent swing knee.
q = robot.standing_configuration(stride=0.25)
q[robot.coordinate_names.index("q2_left")] += 0.6  # rad, swing knee
dq = np.zeros(robot.nq)
print(
    "hip at",
    robot.hip_position(q).round(4),
    "m; swing foot at",
    robot.swing_foot_position(q).round(4),
    "m",
)

# 4. Stance-phase dynamics D ddq + C dq + G = B u. With the motors off the robot starts to fall
#    about its stance foot; the ground reaction force is the stance constraint's force.
u = np.zeros(robot.nu)
ddq = robot.forward_dynamics(q, dq, u)
print("D(q) [kg m^2] =\n", robot.mass_matrix(q).round(3))
print("motors off: ddq =", ddq.round(3), "rad/s^2")
grf = robot.ground_reaction(q, dq, u)
print(
    f"ground reaction [F_T, F_N] = {grf.round(3)} N (the weight is "
    f"{robot.total_mass * robot.gravity:.2f} N; a falling robot presses less)"
)

# 5. An impact at a touchdown posture (both feet on the ground): the swing foot stops dead and
#    the legs swap.
q_minus = robot.standing_configuration(stride=0.25)
dq_minus = np.array([0.0, 1.0, 0.0, -0.5, 0.0])  # rad/s
impact = robot.impact_map(np.r_[q_minus, dq_minus])
print("impulse [F_T, F_N] =", impact.impulse.round(4), "N s; valid:", impact.is_valid(mu=0.6))
print("post-impact state (legs swapped):", impact.x_plus.round(4))

# 6. Look at it in a browser.
page = export_pose_html(robot, q, out / "my_biped.html")
print("pose written to", page)
try:
    print("wrote", save_screenshot(page, out / "my_biped.png", size=(900, 500)))
except VisualizationError as exc:  # no Chromium or playwright here
    print(f"skipped the screenshot: {exc}")

# 7. A gait for it: IPOPT on exact derivatives, every constraint checked on 2001 phases, then a
#    10-step closed-loop walk. The description's joint limits are design limits (its knees are
#    marked: they never bend backward); a leg joint without limits would be warned about.
result = biped_pin.optimize_gait(robot, biped_pin.GaitProblem(target_speed=0.6))
print(result.message)
print(
    f"success {result.success}; cost {result.cost:.1f} N^2 m s; active: {'; '.join(result.active)}"
)
biped_pin.save_gait(out / "my_biped_gait.json", result.gait, robot)
print("wrote", out / "my_biped_gait.json", "(walk it: biped-pin walk --urdf ... --description ...")
