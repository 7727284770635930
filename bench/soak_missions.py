"""Soak: N missions in a row against one simulator + autopilot pair at lockstep speed.

Prints, per round, whether it flew and both processes' resident memory (MiB) and open file
descriptors, then the growth from round 2 to the last. Asserts nothing.

Run: python bench/soak_missions.py [--missions 50]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from tests.hardening.soak import fly_missions
from tests.integration.stack import Stack


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--missions", type=int, default=50, help="missions flown in a row (default 50)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="qspse-soak-") as tmp:
        stack = Stack(Path(tmp)).start()
        try:
            record = fly_missions(stack, Path(tmp), args.missions)
        finally:
            stack.stop()
    for i, ok in enumerate(record.flown):
        cells = "  ".join(f"{n} {record.rss_mib[n][i]:6.1f} MiB {record.fds[n][i]:3d} fds" for n in record.rss_mib)
        print(f"mission {i + 1:3d}: {'flown' if ok else 'FAILED'}  {cells}")
    print(f"flown {sum(record.flown)} of {len(record.flown)}")
    failed = [out for ok, out in zip(record.flown, record.outputs) if not ok]
    if failed:
        print("the first failure's output:\n" + failed[0][-600:])
    for n in record.rss_mib:
        rss, fds = record.rss_mib[n], record.fds[n]
        if len(rss) > 1:
            print(
                f"{n}: resident {rss[1]:.1f} -> {rss[-1]:.1f} MiB ({rss[-1] - rss[1]:+.2f}), fds {fds[1]} -> {fds[-1]}"
            )


if __name__ == "__main__":
    main()
