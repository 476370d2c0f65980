"""Engine tests: put the repository root on sys.path so ``import codim_addon`` finds the source."""

import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))
