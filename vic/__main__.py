"""python -m vic: the vic-run command line."""

from vic.cli.main import main

main(prog_name="vic-run")
