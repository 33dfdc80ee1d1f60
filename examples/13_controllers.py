"""Example 13: three controllers on one gait, and a torque limit below the gait's peak.

Run: ``python examples/13_controllers.py``. Walks the shipped 3-link gait with feedback
linearization, the CLF-QP and the joint-space PD baseline, then the CLF-QP with the motors
limited to 80 % of the orbit's peak motor torque, which it keeps (with the friction cone) by
construction, beside feedback linearization clipped at 80 % of its peak input (the 3-link
biped's inputs are the report's coordinates' torques, not the motors'). Prints a table.
"""

import numpy as np

import biped_pin

biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
x0 = gait.state(gait.theta_plus, orbit.dtheta_plus)  # on the orbit, right after an impact
STEPS = 4


def peak_motor_torque(walk: biped_pin.WalkResult) -> float:
    """Largest |motor torque| [N m] over every sample (the URDF joints' torques, K u)."""
    return max(float(np.abs(biped.motor_torques(u)).max()) for s in walk.steps for u in s.u)


orbit_peak = max(float(np.abs(biped.motor_torques(u)).max()) for u in orbit.u)
print(f"orbit: period {orbit.period:.4f} s, peak motor torque {orbit_peak:.2f} N m")
print(f"{'controller':34s} {'status':12s} {'last period':>11s} {'peak motor':>10s}")
limit = 0.8 * orbit_peak
input_peak = orbit.peak_torque  # |u|: feedback linearization's u_max clips the inputs
for label, controller in [
    ("feedback linearization", biped_pin.FeedbackLinearization(biped, gait)),
    ("CLF-QP (URDF limits)", biped_pin.ClfQp(biped, gait)),
    ("joint PD (400 N m/rad)", biped_pin.JointPD(biped, gait)),
    (f"CLF-QP, motors <= {limit:.1f} N m", biped_pin.ClfQp(
        biped, gait, biped_pin.ClfQpSettings(u_max=limit)
    )),
    (f"FL clipped, |u| <= {0.8 * input_peak:.1f} N m", biped_pin.FeedbackLinearization(
        biped, gait, u_max=0.8 * input_peak
    )),
]:  # fmt: skip
    walk = biped_pin.simulate(biped, controller, x0, STEPS)
    period = walk.steps[-1].period
    print(f"{label:34s} {walk.status.value:12s} {period:11.4f} {peak_motor_torque(walk):10.2f}")
