"""``python -m idiorust``: the command line (see :mod:`idiorust.cli`)."""

from idiorust.cli import main

raise SystemExit(main())
