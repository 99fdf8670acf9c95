"""The ``geardyn`` command line: ``geardyn.cli.main:main`` (see ``docs/study.md``)."""
