"""`python -m dembody.cli ...`."""

from dembody.cli.main import main

main()
