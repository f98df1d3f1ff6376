"""``python -m thrustvec_opt``: same as the ``thrustvec`` console script."""
import sys

from .cli import main

sys.exit(main())
