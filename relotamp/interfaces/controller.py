"""Controller interface: a path tracker that turns a timed trajectory and the car's measured
state into drive commands.

One contract serves the physics simulator and the car executor, so a controller is pure
Python/numpy and knows nothing of Drake or ROS.  A component's constructor stores its
options only; `start` makes the per-run `Tracker`, which holds the state of one run (the
progress along the path, filters), so one controller instance can track many trajectories,
one after another or at once.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from relotamp.plan.timing import TimedTrajectory


@dataclass(frozen=True)
class CarLimits:
    """What the car can do: the bicycle model's wheelbase (m), steering limit (rad), servo
    rate (rad/s), speed (m/s) and acceleration (m/s^2) limits."""

    wheelbase: float
    max_steering: float
    max_steering_rate: float
    max_speed: float
    max_acceleration: float


@dataclass(frozen=True)
class CarState:
    """The measured rear-axle pose (m, m, rad), signed speed along the heading (m/s) and
    the current steering angle (rad, left positive)."""

    x: float
    y: float
    theta: float
    speed: float = 0.0
    steering: float = 0.0


@dataclass(frozen=True)
class DriveCommand:
    """Signed speed (m/s, negative in reverse) and steering angle (rad) to apply now; what a
    MuSHR `AckermannDriveStamped` carries."""

    speed: float
    steering: float


class Tracker(ABC):
    """One run of a controller along one timed trajectory."""

    @abstractmethod
    def command(self, t: float, state: CarState) -> DriveCommand:
        """The command at time `t` (s since the trajectory's start) for the measured `state`;
        within the car's limits.  After the end of the trajectory it commands a stop."""

    @property
    @abstractmethod
    def finished(self) -> bool:
        """True once the car has reached the trajectory's end and been commanded to stop."""

    @property
    @abstractmethod
    def cross_track_error(self) -> float:
        """The lateral distance (m) from the last measured pose to the path near it."""


class Controller(ABC):
    """Tracks a `TimedTrajectory` forward and in reverse.

    Contract (checked by `relotamp.testing.check_controller`): `start` never modifies the
    trajectory; commands respect `CarLimits`; a kinematic car fed the commands follows the
    trajectory to its end within a few centimetres; the tracker reports `finished`.
    """

    @abstractmethod
    def start(self, trajectory: TimedTrajectory, limits: CarLimits) -> Tracker:
        """A tracker for one run along `trajectory` with a car of these `limits`."""
