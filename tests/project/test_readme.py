"""The README is a front door that stays true: at most 1,200 words, its links and
picture there, and its Python quick start runs as written."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_readme_is_at_most_1200_words():
    assert len(README.split()) <= 1200


def test_every_link_and_picture_of_the_readme_is_there():
    targets = re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", README)
    assert targets
    missing = [t for t in targets if not (ROOT / t).exists()]
    assert not missing, missing


def test_the_python_quick_start_runs(tmp_path):
    (snippet,) = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    run = subprocess.run([sys.executable, "-c", snippet], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600)  # fmt: skip
    assert run.returncode == 0, run.stdout + run.stderr
    assert "planned" in run.stdout and "check: OK" in run.stdout
    assert (tmp_path / "out" / "box-sequence" / "plan.json").is_file()
