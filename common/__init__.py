"""The lower layer every process shares: frames and units, geodesy, the MAVLink link layer and
codecs (with the simulator-link contract), modes and enums, the port and id map, parameter wire
encoding, the airframe description, build and CPU helpers. It imports no other package of ours.

Importing it selects MAVLink 2 for pymavlink: `pymavlink.mavutil` reads $MAVLINK20 once, when it
is first imported, and every package of ours imports `common` (in its own `__init__`) before any
pymavlink module."""

import os

from common.build import compiled  # imports no pymavlink

os.environ.setdefault("MAVLINK20", "1")
compiled()  # before the first compiled module is imported: stale extensions are kept out
