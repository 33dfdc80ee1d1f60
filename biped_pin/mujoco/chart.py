"""MuJoCo's state and contacts read in the package's coordinates: what both drivers share.

The walking and running drivers (:mod:`.walk`, :mod:`.run`) tick MuJoCo and run the package's
controllers on the package's state ``[q, dq]``, with the stance leg relabelled as the first leg
every step. :class:`MujocoChart` is that reading, built once per driver from a
:class:`~biped_pin.mujoco.model.MujocoBiped`:

- :meth:`MujocoChart.state`: MuJoCo's ``qpos``/``qvel`` as ``[q, dq]`` for either stance leg;
- :attr:`MujocoChart.input_force` and :attr:`MujocoChart.dof_index`: where the inputs ``u``
  act on MuJoCo's dofs;
- :meth:`MujocoChart.contacts`: the world contact force on each physical foot.

The chart uses the model's public maps only (``from_generic``, ``input_matrix``,
``motor_torques``, the description's mirror permutation), so it holds for any robot the
package loads.
"""

from __future__ import annotations

import numpy as np

from .._validation import instance
from ..exceptions import ParameterError
from .model import MujocoBiped

__all__ = ["MujocoChart"]


class MujocoChart:
    """The package's coordinates of a MuJoCo model's state, per stance leg.

    Attributes:
        model: the :class:`MujocoBiped`.
        nq: the package's configuration size ``n``.
        input_force: generalized force on the stance-relabelled generic dofs per input, with the
            pitch's sign of MuJoCo [-], shape (n, m):
            ``qfrc[dof_index[stance]] = input_force @ u``.
        motor_map: the actuated joints' torques per unit input [-], shape (joints, m):
            ``motor_map @ u`` is ``biped.motor_torques(u)`` [N m].
        qpos_index: MuJoCo's ``qpos`` entries of the generic coordinates, per stance leg.
        dof_index: MuJoCo's dof entries of the generic coordinates, per stance leg.

    Args:
        model: the robot's compiled MuJoCo model.
    """

    def __init__(self, model: MujocoBiped) -> None:
        instance(model, MujocoBiped, "model")
        biped = model.biped
        n = biped.nq
        self.model = model
        self.nq = n
        self._mj = model.mujoco
        # The chart as a matrix: q = P g + p, g the generic coordinates (public maps only).
        p = biped.from_generic(np.zeros(n))
        self._P = np.column_stack([biped.from_generic(e) - p for e in np.eye(n)])
        self._p = p
        self._sign = model.generic_sign
        # Generalized force on the generic coordinates of the inputs u (virtual work), as the
        # force on MuJoCo's dofs (with the pitch's sign).
        self.input_force = (self._P.T @ biped.input_matrix) * model.generic_sign[:, None]
        self.motor_map = np.column_stack([biped.motor_torques(e) for e in np.eye(biped.nu)])
        perm = biped.description.mirror_permutation
        self.qpos_index = (model.generic_qpos, model.generic_qpos[perm])
        self.dof_index = (model.generic_dof, model.generic_dof[perm])
        self._force = np.zeros(6)  # mj_contactForce's output buffer (reused)

    def state(self, data, stance: int) -> np.ndarray:
        """The package's state of MuJoCo's.

        Args:
            data: MuJoCo's ``MjData`` of :attr:`model`.
            stance: the physical stance leg (0: the description's first leg, 1: the second).

        Returns:
            ``[q, dq]`` with ``stance`` relabelled as the first leg [rad, rad/s], shape (2 n,).

        Raises:
            ParameterError: for a stance leg other than 0 or 1 (``data`` is not checked: the
                drivers call this every tick).
        """
        if stance not in (0, 1):
            raise ParameterError(f"stance must be 0 or 1, got {stance!r}")
        g = data.qpos[self.qpos_index[stance]] * self._sign
        dg = data.qvel[self.dof_index[stance]] * self._sign
        return np.concatenate([self._P @ g + self._p, self._P @ dg])

    def contacts(self, data, force: np.ndarray, touching: list) -> None:
        """The world contact force on each physical foot, written into the arguments.

        Args:
            data: MuJoCo's ``MjData`` of :attr:`model` after a step or a forward pass.
            force: written: ``[F_x, F_z]`` on each foot [N], shape (2, 2).
            touching: written: whether each foot has a contact, a list of two booleans.
        """
        force[:] = 0.0
        touching[0] = touching[1] = False
        if data.ncon == 0:
            return
        mj, m = self._mj, self.model.model
        feet = self.model.foot_geoms
        buffer = self._force
        for i in range(data.ncon):
            con = data.contact[i]
            g1, g2 = con.geom1, con.geom2
            if g1 in feet:
                k, sign = feet.index(g1), -1.0  # MuJoCo's force acts on geom2 along +normal
            elif g2 in feet:
                k, sign = feet.index(g2), 1.0
            else:
                continue
            mj.mj_contactForce(m, data, i, buffer)
            world = sign * (con.frame.reshape(3, 3).T @ buffer[:3])
            force[k, 0] += world[0]
            force[k, 1] += world[2]
            touching[k] = True
