"""geardyn command-line interface (click commands; the group lives in ``geardyn.cli.main``)."""
