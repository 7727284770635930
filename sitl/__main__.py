"""`python -m sitl`: the simulated quadrotor with its elastic-cable load, over MAVLink 2 / UDP."""

from __future__ import annotations

import logging
import signal
import sys

from common.cpu import pin_to_cpu
from sitl.options import parse
from sitl.server import serve


def main(argv: list[str] | None = None) -> int:
    """Parse the options, log to stderr and serve until done or stopped."""
    opts = parse(argv)
    if opts.cpu is not None:
        pin_to_cpu(opts.cpu)
    logging.basicConfig(
        level=logging.INFO, stream=sys.stderr, format=f"sitl[{opts.instance}] %(levelname)s %(message)s"
    )
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    return serve(opts)


if __name__ == "__main__":
    sys.exit(main())
