"""``python -m sheardiff.cli``: the same as the ``sheardiff`` command."""
from sheardiff.cli import main

if __name__ == "__main__":
    main(prog_name="sheardiff")
