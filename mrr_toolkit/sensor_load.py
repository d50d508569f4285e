"""What the reference motion asks of each joint's torque sensor.

Unlike every bound of :mod:`bounds`, this depends on the modules *above* a joint: its sensor
carries everything outboard of it. It is the one thing that adding a module on top changes for
the modules below, and a sensor driven past its full scale clips the very signal eq. (7) relies
on. Computed exactly, as the sensor torques tau_s of the plant moving along the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import RobotModel


@dataclass(frozen=True)
class SensorLoad:
    """The largest |tau_s| [N m] joint ``name``'s sensor sees along the reference, at time
    ``time`` [s], against its ``full_scale`` [N m]."""

    name: str
    max_torque: float
    time: float
    full_scale: float

    @property
    def within_range(self) -> bool:
        return self.max_torque <= self.full_scale

    def as_dict(self) -> dict:
        return {"name": self.name, "max_torque": self.max_torque, "time": self.time,
                "full_scale": self.full_scale, "within_range": self.within_range}


def reference_sensor_load(robot: RobotModel, references, duration: float,
                          step: float = 0.005) -> tuple[SensorLoad, ...]:
    """Per joint, the peak sensor torque of the exact plant following ``references`` for
    ``duration`` [s], sampled every ``step`` [s] from t = 0 (the same instants for any
    duration)."""
    t = np.arange(0.0, duration + 0.5 * step, step)
    samples = t.size
    states = [r.evaluate(t) for r in references]
    q, qd, qdd = (np.column_stack([s[k] for s in states]) for k in range(3))
    tau = np.array([robot.sensor_torques(q[k], qd[k], qdd[k]) for k in range(samples)])
    peak = np.abs(tau).argmax(axis=0)
    return tuple(SensorLoad(name, float(abs(tau[peak[i], i])), float(t[peak[i]]),
                            robot.modules[i].sensor.full_scale)
                 for i, name in enumerate(robot.joint_names))
