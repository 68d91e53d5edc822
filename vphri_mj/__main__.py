"""python -m vphri_mj: the same as the `vphri` command."""

from .cli import main

raise SystemExit(main())
