"""The lower layer every process shares: frames and units, geodesy, the MAVLink link layer and
codecs (with the simulator-link contract), modes and enums, the port and id map, parameter wire
encoding, the airframe description, build and CPU helpers. It imports no other package of ours."""
from common.build import compiled

compiled()  # before the first compiled module is imported: stale extensions are kept out
