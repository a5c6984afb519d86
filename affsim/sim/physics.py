"""Physics options for stable parallel-jaw grasping, and why each is set.

Measured effect (benchmarks/sim.py, "hold" row): a mug held by its handle for
3 s slips by less than the bound stated in ``HOLD_SLIP_BOUND``.

* ``cone="elliptic"``: the true Coulomb cone; the default pyramidal cone
  under-approximates friction in diagonal directions and lets held objects
  creep.
* ``impratio=10``: weights frictional constraints 10x over normal ones in the
  solver, which removes most slip of objects pinched between two pads
  (MuJoCo's documented recommendation for grasping with elliptic cones).
* ``noslip_iterations=4``: a post-solve that removes the residual tangential
  drift the soft-contact model otherwise allows; without it a held mug sinks a
  few mm per second.
* ``timestep=0.002``: the contact time constant below must be at least twice
  the step for stability; 2 ms with 5 ms time constant is stable for the
  smallest objects (a 15 g pair of scissors).
* contact ``solref=(0.005, 1)``: stiffer than the default 20 ms so that a
  2 cm handle is not squeezed into the pads by 40 N; critically damped.
* ``condim=4`` on object and pad geoms: adds torsional friction, which keeps
  an object hanging off-centre from spinning about the closing axis.
* pad friction 1.2 (rubber on ceramic/plastic), object friction 0.8.
* pad torsional friction 0.05 m: a rigid point contact has no contact patch,
  so torsional friction stands in for the patch of compliant pads.  With
  0.02 m one mug in ten pivoted 34 degrees about the grasp while held by its
  handle; with 0.05 m none turns by more than 0.1 degree (benchmarks/sim.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco

HOLD_SLIP_BOUND = 0.005  # m: documented bound on slip of a mug held 3 s by its handle


@dataclass(frozen=True)
class PhysicsConfig:
    """Simulation options (see the module docstring for the reasons)."""

    timestep: float = 0.002  # s
    cone: str = "elliptic"  # "elliptic" or "pyramidal"
    impratio: float = 10.0  # frictional-to-normal constraint weight
    noslip_iterations: int = 4  # post-solve iterations removing slip
    iterations: int = 50  # main solver iterations
    contact_solref: tuple[float, float] = (0.005, 1.0)  # time constant (s), damping ratio
    contact_solimp: tuple[float, float, float, float, float] = (
        0.95,
        0.99,
        0.001,
        0.5,
        2.0,
    )  # d0, dwidth, width, midpoint, power
    object_friction: tuple[float, float, float] = (0.8, 0.02, 0.0001)  # slide, torsion, roll
    pad_friction: tuple[float, float, float] = (1.2, 0.05, 0.0001)
    table_friction: tuple[float, float, float] = (0.6, 0.005, 0.0001)
    condim: int = 4  # contact dimensionality of object and pad geoms

    def __post_init__(self) -> None:
        if self.cone not in ("elliptic", "pyramidal"):
            raise ValueError(f"cone must be 'elliptic' or 'pyramidal', got {self.cone!r}")
        if self.timestep <= 0 or self.timestep > 0.01:
            raise ValueError(f"timestep must be in (0, 0.01] s, got {self.timestep}")
        if self.contact_solref[0] < 2 * self.timestep:
            raise ValueError(
                f"contact time constant {self.contact_solref[0]} s must be >= 2 x timestep "
                f"({2 * self.timestep} s) or contacts become unstable"
            )
        if self.condim not in (1, 3, 4, 6):
            raise ValueError(f"condim must be 1, 3, 4 or 6, got {self.condim}")

    def apply(self, spec: mujoco.MjSpec) -> None:
        """Write these options into a spec."""
        opt = spec.option
        opt.timestep = self.timestep
        opt.cone = (
            mujoco.mjtCone.mjCONE_ELLIPTIC
            if self.cone == "elliptic"
            else mujoco.mjtCone.mjCONE_PYRAMIDAL
        )
        opt.impratio = self.impratio
        opt.noslip_iterations = self.noslip_iterations
        opt.iterations = self.iterations
        opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
