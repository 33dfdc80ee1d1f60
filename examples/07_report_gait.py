"""Example 7: what the report's gait really does.

Run: ``python examples/07_report_gait.py``. The report's f (section V-A, with f1 = -0.2819) is
rebuilt with its own parametrization of the Bezier coefficients and analysed: impact-invariance
residual, swing-foot penetration, violated constraints, and the correct restricted fixed point
beside the report's claimed dq1- = -1.8221 rad/s. Then its 10 steps are reproduced: its
controller values, its phase guard, from the impact of its pre-impact state (section V-B).
"""

import biped_pin

analysis = biped_pin.analyze_seed_gait()
print(analysis.summary())
print()
print("For comparison, the shipped optimal gait:")
biped = biped_pin.ThreeLinkBiped()
gait = biped_pin.default_gait()
orbit = biped_pin.ZeroDynamics(biped, gait).periodic_orbit()
residual = biped_pin.impact_invariance_residual(biped, gait)
print(f"  invariance residual {residual.max_abs:.1e}, {orbit.message}")
print(
    f"  period {orbit.period:.4f} s, speed {orbit.speed:.4f} m/s, peak torque "
    f"{orbit.peak_torque:.2f} N m, cost {orbit.cost:.2f} N^2 m s"
)

print()
reproduction = biped_pin.report_walk()
print(reproduction.summary())
