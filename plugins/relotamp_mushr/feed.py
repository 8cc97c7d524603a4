"""What the executor observes: a scaled clock and the pose streams of the car and objects.

A pose is kept with its receive time on the executor's clock (freshness is judged on
arrival, so a car whose clock differs from the laptop's is not taken for stale) and its
stamp (speed is estimated from stamps, so network jitter does not make the car look
faster or slower).  Poses arrive in the pose frame and are kept in the room frame:
X_room = frame * X_observed, `frame` being the pose frame's origin in the room.
"""

from __future__ import annotations

import math
import time
from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from relotamp.geometry.se2 import FloatArray, compose
from relotamp.rosbridge.messages import parse_pose_stamped


class Clock:
    """Seconds since creation, times `scale` (the simulator's speedup; 1 on a car)."""

    def __init__(self, scale: float = 1.0):
        self.scale = float(scale)
        self._m0 = time.monotonic()

    def of(self, monotonic: float) -> float:
        return (monotonic - self._m0) * self.scale

    def now(self) -> float:
        return self.of(time.monotonic())

    def monotonic_at(self, t: float) -> float:
        return self._m0 + t / self.scale


@dataclass(frozen=True)
class PoseSample:
    t: float  # receive time, executor clock (s)
    stamp: float  # the message's stamp (s)
    pose: FloatArray  # (3,) in the room frame


class PoseTrack:
    """The recent poses of one rigid body (car or object)."""

    def __init__(self, clock: Clock, frame: tuple[float, float, float], keep: int = 200):
        self.clock = clock
        self.X_room_frame = np.array(frame, dtype=float)
        self.samples: deque[PoseSample] = deque(maxlen=keep)
        self.malformed = 0

    def on_message(self, msg: dict[str, Any], received: float) -> None:
        """Subscription callback (`received`: time.monotonic())."""
        try:
            stamp, x, y, th = parse_pose_stamped(msg)
        except ValueError:
            self.malformed += 1
            return
        pose = compose(self.X_room_frame, np.array([x, y, th]))
        self.samples.append(PoseSample(self.clock.of(received), stamp, pose))

    @property
    def last(self) -> PoseSample | None:
        return self.samples[-1] if self.samples else None

    def age(self, now: float) -> float:
        """Executor seconds since the last pose arrived (inf if none did)."""
        return now - self.samples[-1].t if self.samples else math.inf

    def rate(self, now: float, window: float) -> float:
        """Poses received per executor second over the last `window` seconds."""
        n = sum(1 for s in self.samples if s.t >= now - window)
        return n / window

    def stamp_ratio(self, window: float) -> float | None:
        """How fast the stamps advance against the executor's clock over the recent
        `window` (1 when they agree; None with too few poses)."""
        if len(self.samples) < 3:
            return None
        last = self.samples[-1]
        first = next((s for s in self.samples if s.t >= last.t - window), None)
        if first is None or last.t - first.t < 0.5 * window:
            return None
        return (last.stamp - first.stamp) / (last.t - first.t)

    def speed(self, span: float = 0.08) -> float:
        """Signed speed along the heading (m/s) over the last `span` seconds of stamps."""
        if len(self.samples) < 2:
            return 0.0
        last = self.samples[-1]
        ref = None
        for s in reversed(self.samples):
            ref = s
            if last.stamp - s.stamp >= span:
                break
        dt = last.stamp - ref.stamp
        if dt <= 1e-6:
            return 0.0
        d = last.pose[:2] - ref.pose[:2]
        heading = last.pose[2]
        return float((d[0] * math.cos(heading) + d[1] * math.sin(heading)) / dt)
