"""Example 8: bring your own biped: from a URDF and a TOML description to a verified walk.

Run: ``python examples/08_your_robot.py`` (about 20 to 60 s). The script writes RABBIT's URDF,
its description and its gait problem into an output folder as a user would have them (rooted at
the torso, ``continuous`` joints, no foot frames), loads the robot with ``biped_pin.load_robot``,
checks the model, designs a gait (IPOPT, then every constraint checked on 2001 phases and a
10-step check walk), writes the gait file, walks it 12 steps from its orbit, proves it stable
with the full-order Poincare map and prints the figures. It exits with status 1 when the gait
is not verified, the walk does not complete or the orbit is not stable. Replace the three files
by your own robot's (``BIPED_PIN_EXAMPLE_OUT`` sets the folder).
"""

import os
import sys
from importlib import resources
from pathlib import Path

import numpy as np

import biped_pin
from biped_pin.views.visualization import export_pose_html

OUT = Path(os.environ.get("BIPED_PIN_EXAMPLE_OUT", "example-out"))
OUT.mkdir(parents=True, exist_ok=True)

#: Steps of the closed-loop walk (the design's own check walk is ``problem.verify_steps``).
WALK_STEPS = 12
#: Exit status when the gait, the walk or its stability fails.
EXIT_NOT_VERIFIED = 1

# 1. A robot's files. Here: RABBIT, as shipped (biped_pin/data/rabbit.urdf and rabbit.toml;
#    biped_pin.rabbit_urdf() and rabbit_description() are the same text). The description says
#    what a URDF does not: the legs (for the leg swap), each foot's contact point, the motors,
#    the torso link and the phase variable. The gait problem is the one whose optimum is
#    RABBIT's shipped gait (biped_pin/data/rabbit_gait_problem.toml).
urdf, toml = biped_pin.write_robot(
    OUT, "my_biped", biped_pin.rabbit_urdf(), biped_pin.rabbit_description()
)
shipped_problem = resources.files("biped_pin").joinpath("data", "rabbit_gait_problem.toml")
problem_file = OUT / "my_biped_problem.toml"
problem_file.write_text(shipped_problem.read_text(encoding="utf-8"), encoding="utf-8")
print(toml.read_text(encoding="utf-8"))

# 2. Load it. The package adds the planar floating base (x, z, pitch) and holds the first leg's
#    foot on the ground: the stance-phase model. Loading checks the URDF against the
#    description, and that the legs are mirror images (an error names the link that differs).
robot = biped_pin.load_robot(urdf, toml)
print(robot.summary())
print("coordinates:", robot.coordinate_names, "[rad]")

# 3. A posture from the URDF alone (torso upright, a stride of 0.25 rad, the swing knee bent),
#    its dynamics with the motors off, and a web page of it.
q = robot.standing_configuration(stride=0.25)
q[robot.coordinate_names.index("q2_left")] += 0.6  # rad, swing knee
dq = np.zeros(robot.nq)
print("D(q) [kg m^2] =\n", robot.mass_matrix(q).round(3))
print("motors off: ddq =", robot.forward_dynamics(q, dq, np.zeros(robot.nu)).round(3), "rad/s^2")
print("pose written to", export_pose_html(robot, q, OUT / "my_biped.html"))

# 4. Design a gait: IPOPT on exact derivatives, every constraint checked on 2001 phases (the
#    dense check), then a closed-loop check walk. result.success means all three held.
problem = biped_pin.GaitProblem.from_toml(problem_file)
result = biped_pin.optimize_gait(robot, problem)
print(result.message)
if not result.success:
    print(f"gait verified: no ({', '.join(result.failed)} failed)")
    sys.exit(EXIT_NOT_VERIFIED)
gait = result.gait
biped_pin.save_gait(OUT / "my_biped_gait.json", gait, robot)
print("wrote", OUT / "my_biped_gait.json")

# 5. Walk it: feedback linearization on the full model, from the orbit's post-impact state, with
#    the problem's friction coefficient (a slipping stance foot ends the walk; the optimum uses
#    the friction cone to its edge, so a start off the orbit would need more friction than
#    mu = 0.5: the Poincare map below says how a walk off the orbit comes back).
orbit = biped_pin.ZeroDynamics(robot, gait).periodic_orbit()
controller = biped_pin.FeedbackLinearization(robot, gait)
x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)
options = biped_pin.SimulationOptions(mu=problem.mu)
walk = biped_pin.simulate(robot, controller, x0, steps=WALK_STEPS, options=options)
print(walk.summary())

# 6. The full-order Poincare map: its eigenvalues decide whether the walk is stable.
poincare = biped_pin.poincare_analysis(robot, controller)
print(poincare.message)

# 7. The figures.
moduli = np.sort(np.abs(poincare.eigenvalues))[::-1]
walked = len(walk.finished_steps)
verified = bool(result.success and walk.completed and poincare.stable)
print("--- figures ---")
print(f"cost: {result.cost:.2f} N^2 m s ({problem.objective})")
print(
    f"speed: {orbit.speed:.4f} m/s (target {problem.target_speed} m/s; "
    f"walked {walk.average_speed:.4f} m/s)"
)
print(f"period: {orbit.period:.4f} s; step length {orbit.step_length:.4f} m")
print(f"Poincare eigenvalue moduli: {' '.join(f'{m:.4g}' for m in moduli)}")
print(f"spectral radius: {poincare.spectral_radius:.4f}; zero-dynamics slope {orbit.slope:.4f}")
print(f"stable: {poincare.stable}")
print(f"walk: {walk.status.value}, {walked} of {WALK_STEPS} steps")
print(f"gait verified: {'yes' if result.success else 'no'}")
print(f"verified walk: {'yes' if verified else 'no'}")
print(
    f"walk it again: biped-pin walk --urdf {urdf} --description {toml} "
    f"--gait {OUT / 'my_biped_gait.json'}"
)
sys.exit(0 if verified else EXIT_NOT_VERIFIED)
