"""What the command-line modules share: the one-line error of the bad-input contract."""

import typer


def fail(message: str) -> None:
    """Print ``error: message`` on stderr and exit with status 2."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(2)
