import sys
from pathlib import Path

# lets the tests import the loopback helper under any pytest import mode
sys.path.insert(0, str(Path(__file__).parent))
