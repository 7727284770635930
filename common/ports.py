"""The port and id map, as PX4 SITL's: instance i adds i to every port and has system id i + 1.

The one exception, as in PX4: every instance streams to the ground station on 14550, so a
ground station sees a fleet on one port and tells the vehicles apart by system id.
"""

from __future__ import annotations

from dataclasses import dataclass

SIM_BASE = 4560  #: the simulator binds 127.0.0.1:(4560 + i); the autopilot talks to it
GCS_LOCAL_BASE = 18570  #: the autopilot's ground-station link binds 18570 + i
GCS_REMOTE = 14550  #: ... and streams to 14550 (every instance)
API_LOCAL_BASE = 14580  #: the autopilot's API / offboard link binds 14580 + i
API_REMOTE_BASE = 14540  #: ... and streams to 14540 + i (MAVSDK's udpin://0.0.0.0:14540)
AUTOPILOT_COMPONENT = 1  #: MAV_COMP_ID_AUTOPILOT1
SIM_COMPONENT = 51  #: the simulator's component id
GCS_SYSTEM, GCS_COMPONENT = 255, 190  #: our ground station's ids (MAV_COMP_ID_MISSIONPLANNER)
GCS_LISTEN_URL = f"udpin:0.0.0.0:{GCS_REMOTE}"  #: where a ground station hears every local vehicle


def system_id(instance: int) -> int:
    """The MAVLink system id of instance i (i + 1)."""
    return instance + 1


@dataclass(frozen=True, slots=True)
class Ports:
    """UDP ports of instance i on 127.0.0.1."""

    instance: int

    @property
    def sim(self) -> int:
        """The simulator's port (the autopilot talks to it)."""
        return SIM_BASE + self.instance

    @property
    def gcs(self) -> int:
        """The autopilot's ground-station link (it sends to 14550 until someone talks to it here)."""
        return GCS_LOCAL_BASE + self.instance

    @property
    def api(self) -> int:
        """The autopilot's API / offboard link (it sends to 14540 + i until someone talks to it here)."""
        return API_LOCAL_BASE + self.instance

    @property
    def api_remote(self) -> int:
        """Where the API link sends until someone talks to it (MAVSDK's udpin://0.0.0.0:14540 for instance 0)."""
        return API_REMOTE_BASE + self.instance

    @property
    def gcs_url(self) -> str:
        """pymavlink URL that talks first to the ground-station link."""
        return f"udpout:127.0.0.1:{self.gcs}"

    @property
    def api_url(self) -> str:
        """pymavlink URL that talks first to the API link."""
        return f"udpout:127.0.0.1:{self.api}"
