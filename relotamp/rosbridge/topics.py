"""MuSHR topic names for ROS 1 and ROS 2, one place for the executor and the simulator.

Commands go to the navigation input of the car's Ackermann mux (ROS 1:
`/<car>/mux/ackermann_cmd_mux/input/navigation`, ROS 2: `/<car>/mux/input/navigation`).
Poses default to the motion-capture convention of `vrpn_client_ros`
(`/vrpn_client_node/<rigid body>/pose`), for the car and for each object, which is how the
paper's runs observed them; both patterns are configurable.
"""

from __future__ import annotations

from dataclasses import dataclass

from relotamp.rosbridge.messages import RosVersion, check_ros, drive_type, pose_type

DEFAULT_CAR = "car"
DEFAULT_POSE_PATTERN = "/vrpn_client_node/{name}/pose"


def navigation_topic(car: str, ros: int) -> str:
    """The navigation input of the car's mux."""
    if check_ros(ros) == 1:
        return f"/{car}/mux/ackermann_cmd_mux/input/navigation"
    return f"/{car}/mux/input/navigation"


@dataclass(frozen=True)
class CarTopics:
    """The topics and types of one car: commands, its pose, its objects' poses."""

    ros: RosVersion
    car: str
    command: str
    pose: str
    object_pattern: str

    @classmethod
    def make(
        cls,
        ros: int = 1,
        car: str = DEFAULT_CAR,
        command: str | None = None,
        pose: str | None = None,
        object_pattern: str = DEFAULT_POSE_PATTERN,
    ) -> CarTopics:
        """Defaults from the car name and ROS version; any topic may be given instead."""
        ros = check_ros(ros)
        if not car or "/" in car:
            raise ValueError(f"a car name is one ROS name segment, got {car!r}")
        if "{name}" not in object_pattern:
            raise ValueError(f"the object pose pattern needs '{{name}}', got {object_pattern!r}")
        for topic in (command, pose):
            if topic is not None and not topic.startswith("/"):
                raise ValueError(f"topics are absolute ROS names starting with '/', got {topic!r}")
        return cls(
            ros=ros,
            car=car,
            command=command or navigation_topic(car, ros),
            pose=pose or DEFAULT_POSE_PATTERN.format(name=car),
            object_pattern=object_pattern,
        )

    def object_pose(self, name: str) -> str:
        return self.object_pattern.format(name=name)

    @property
    def pose_type(self) -> str:
        return pose_type(self.ros)

    @property
    def command_type(self) -> str:
        return drive_type(self.ros)
