"""The README's "From Python" lines run as written."""

import os
import re
import subprocess
import sys
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def _from_python_block() -> str:
    text = README.read_text()
    section = text.split("## From Python", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, flags=re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_the_from_python_section_runs_in_ten_lines(tmp_path):
    code = _from_python_block()
    assert len([line for line in code.splitlines() if line.strip()]) <= 10
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(
        [sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    speed = float(proc.stdout.split()[0])
    assert 0.05 < speed < 0.3  # along-coast m/s, the order of Eq. 41's 0.13
    assert (tmp_path / "straight_coast.png").stat().st_size > 10_000
