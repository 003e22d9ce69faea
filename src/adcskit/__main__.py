"""``python -m adcskit``: the ``adcskit`` command line."""

from adcskit.cli import app

app(prog_name="adcskit")
