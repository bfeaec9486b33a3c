"""Regenerate everything under ``sdf/``: ``python -m drake_grasp.assets [SDF_ROOT]``."""

import sys
from pathlib import Path

from drake_grasp.assets.build import write_all
from drake_grasp.paths import sdf_root

root = Path(sys.argv[1]) if len(sys.argv) > 1 else sdf_root()
for path in write_all(root):
    print(path)
