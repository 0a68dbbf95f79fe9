"""``python -m gsp_jax.cli``: the ``gsp-jax`` command."""

import sys

from ._main import main

sys.exit(main())
