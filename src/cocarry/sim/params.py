"""Parameters of the simulated world: robot, bar, arm, sensor and time stepping."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cocarry.errors import ParameterError


def _check_positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not (isinstance(value, int | float) and math.isfinite(value) and value > 0):
            raise ParameterError(f"{type(obj).__name__}.{name} must be > 0, got {value!r}")


@dataclass(frozen=True)
class SensorParams:
    """The wrist force/torque sensor.

    Gaussian noise of ``noise_N`` per axis, a constant ``bias_N`` (x, y in the sensor
    frame), saturation at ``saturation_N`` per axis, sampled at ``rate_hz`` (held between
    samples, stamped with the sample time).
    """

    noise_N: float = 0.3
    bias_N: tuple[float, float] = (0.0, 0.0)
    saturation_N: float = 200.0
    rate_hz: float = 100.0

    def __post_init__(self) -> None:
        _check_positive(self, "saturation_N", "rate_hz")
        if not (math.isfinite(self.noise_N) and self.noise_N >= 0):
            raise ParameterError("SensorParams.noise_N must be >= 0")
        if len(self.bias_N) != 2 or not all(math.isfinite(b) for b in self.bias_N):
            raise ParameterError("SensorParams.bias_N must be two finite numbers")


@dataclass(frozen=True)
class SimParams:
    """The physical world.

    The robot base is kinematic, following the commanded twist through a first-order lag
    of ``wheel_lag_s`` (the robot's own wheel controller, inside the paper's "plant").
    The bar is a dynamic rigid rod of ``bar_mass_kg`` and the cycle's bar length. The
    gripper holds it through a stiff spring-damper (``grip_stiffness_N_per_m``, the
    compliance of wrist and sensor, which is what the sensor measures) and the arm turns it
    about the commanded grasp yaw through a rotational spring-damper
    (``arm_stiffness_Nm_per_rad``), at most ``arm_turn_rate_radps``. Control runs at
    ``control_hz`` with ``substeps`` physics steps per tick.
    """

    control_hz: float = 100.0
    substeps: int = 5
    wheel_lag_s: float = 0.1
    bar_mass_kg: float = 2.5
    bar_radius_m: float = 0.02
    grip_stiffness_N_per_m: float = 8000.0
    grip_damping_ratio: float = 0.7
    arm_stiffness_Nm_per_rad: float = 600.0
    arm_damping_ratio: float = 0.8
    arm_turn_rate_radps: float = 0.7
    sensor: SensorParams = field(default_factory=SensorParams)

    def __post_init__(self) -> None:
        _check_positive(
            self,
            "control_hz",
            "wheel_lag_s",
            "bar_mass_kg",
            "bar_radius_m",
            "grip_stiffness_N_per_m",
            "grip_damping_ratio",
            "arm_stiffness_Nm_per_rad",
            "arm_damping_ratio",
            "arm_turn_rate_radps",
        )
        if not (isinstance(self.substeps, int) and 1 <= self.substeps <= 100):
            raise ParameterError("SimParams.substeps must be an integer in [1, 100]")

    @property
    def dt(self) -> float:
        """Control period (s)."""
        return 1.0 / self.control_hz
