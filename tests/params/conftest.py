import sys
from pathlib import Path

# the in-memory MAVLink loopback and fake clock are shared with the mission tests
sys.path.insert(0, str(Path(__file__).parent.parent / "mission"))
