"""Example 1: load the 3-link biped, evaluate its dynamics and one impact.

Run: ``python examples/01_dynamics.py``. Pinocchio computes everything from the URDF shipped in
``urdf/three_link_biped.urdf``; the second half builds a heavier robot from its parameters.
"""

import numpy as np

import biped_pin

# The shipped robot (Table I of the report): legs 5 kg / 1 m, hip 15 kg, torso 10 kg / 0.5 m.
biped = biped_pin.ThreeLinkBiped()
print(biped.summary())

# A configuration in the CONVENTIONS.md coordinates: stance leg 0.1 rad behind vertical,
# swing leg 0.2 rad in front of it, torso leaning 0.1 rad forward (lean = pi - q1 - q3).
q = np.array([0.1, -0.2, np.pi - 0.2])  # rad
dq = np.array([-1.0, 0.5, 0.3])  # rad/s
u = np.array([5.0, -2.0])  # N m on q2 and q3

D = biped.mass_matrix(q)
C = biped.coriolis_matrix(q, dq)
G = biped.gravity_vector(q)
ddq = biped.forward_dynamics(q, dq, u)
print("D =\n", D.round(4))
print("eigenvalues of D:", np.linalg.eigvalsh(D).round(4), "(all > 0)")
print("ddq =", ddq.round(4), "rad/s^2")
# The equations of motion hold: D ddq + C dq + G = B u.
residual = D @ ddq + C @ dq + G - biped.input_matrix @ u
print("equation-of-motion residual:", np.abs(residual).max())

# Touchdown: swing foot on the ground (q2 = -2 q1) ahead of the stance foot.
x_minus = np.array([-0.25, 0.5, np.pi + 0.25, -1.2, 1.5, 1.2])
print("swing foot at touchdown:", biped.swing_foot_position(x_minus[:3]).round(6), "m")
impact = biped.impact_map(x_minus)
print("x+ =", impact.x_plus.round(4))
print("impulse [F_T, F_N] =", impact.impulse.round(4), "N s; valid:", impact.is_valid(mu=0.6))
ke_minus = biped.kinetic_energy(x_minus[:3], x_minus[3:])
ke_plus = biped.kinetic_energy(impact.x_plus[:3], impact.x_plus[3:])
print(f"kinetic energy {ke_minus:.3f} J -> {ke_plus:.3f} J (the impact dissipates)")

# Another robot: written as a URDF from validated parameters, then loaded by Pinocchio.
heavy = biped_pin.ThreeLinkBiped.from_parameters(
    biped_pin.BipedParameters(torso_mass=20.0, torso_length=0.6)
)
print("heavier torso, D[0, 0] =", heavy.mass_matrix(q)[0, 0].round(4), "kg m^2")
