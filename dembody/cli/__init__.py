"""The `dembody` command line (console script `dembody = "dembody.cli:main"`).

One module per group: `run` (run / check / plot), `verify`, `bucket`, `elevator`, `rig`, `calibrate`,
`fmu`; `common` holds what they share (error exit, provenance, output folders, JSON printing)."""

from dembody.cli.main import app, main

__all__ = ["app", "main"]
