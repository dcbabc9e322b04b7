"""The ``graspplan`` command line: a thin Typer layer over the library (installed as graspplan.cli)."""
