"""``python -m sheardiff.cli ...`` = the ``sheardiff`` command."""
from sheardiff.cli import main

main(prog_name="sheardiff")
