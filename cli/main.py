"""vic-run: the command line of vic."""

from __future__ import annotations

import click

import vic


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(vic.__version__, prog_name="vic-run")
def main() -> None:
    """Learn variable impedance from demonstration and test it in co-simulation."""


@main.command()
@click.option("-o", "--out", type=click.Path(file_okay=False), default=None,
              help="Folder to write into (default: fmu_src/generated of this checkout).")
@click.option("--check", is_flag=True, help="Only check that the folder is up to date.")
def codegen(out: str | None, check: bool) -> None:
    """Generate the WAM's kinematics, Jacobian, g(q) and H(Q) as C with CasADi."""
    from vic.model import codegen as gen

    folder = gen.DEFAULT_OUT if out is None else out
    if check:
        stale = gen.stale_files(folder)
        if stale:
            raise click.ClickException(
                f"{folder}: out of date: {', '.join(stale)}; run `vic-run codegen`")
        click.echo(f"{folder}: up to date")
        return
    for path in gen.write(folder):
        click.echo(f"wrote {path}")
