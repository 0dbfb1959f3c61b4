"""`python -m locosoil.diagrams.cli`: the command line."""

from locosoil.diagrams.cli.main import main

raise SystemExit(main())
