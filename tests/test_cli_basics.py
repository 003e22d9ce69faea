"""`python -m adcskit` is the command line; `validate --help` names every row."""

import os
import subprocess
import sys


def _run(*args):
    return subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True,
                          timeout=120, env={**os.environ, "COLUMNS": "250"})


def test_python_dash_m_adcskit_is_the_cli():
    proc = _run("adcskit", "presets")
    assert proc.returncode == 0 and "compass1-detumble-ideal" in proc.stdout


def test_validate_help_lists_every_row_id():
    from adcskit.validation import ROWS

    proc = _run("adcskit", "validate", "--help")
    assert proc.returncode == 0
    text = " ".join(proc.stdout.split())
    assert all(f" {r.id}," in text or f" {r.id} " in text for r in ROWS)


def test_campaign_help_says_how_the_workers_are_capped():
    proc = _run("adcskit", "campaign", "--help")
    assert proc.returncode == 0
    assert "at most one a chunk and one a core" in " ".join(proc.stdout.split())
