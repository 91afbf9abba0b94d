"""The layer contracts (.importlinter) hold: no module imports a layer above its own, and
sim/'s parts keep their order."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from idiotypic_robot.paths import share_dir

LINT_IMPORTS = Path(sys.executable).parent / "lint-imports"


def test_layers_contract_is_kept() -> None:
    config = share_dir() / ".importlinter"
    out = subprocess.run([str(LINT_IMPORTS), "--config", str(config), "--no-cache"],
                         capture_output=True, text=True, timeout=120, cwd=share_dir())
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-2000:]
    # the package's layers, and the parts of sim/ (world, sensors, contacts) among themselves
    assert "2 kept, 0 broken" in out.stdout
