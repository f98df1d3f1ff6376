"""``python -m thrustvec_opt``: the ``thrustvec`` command line."""
import sys

from .launch import main

sys.exit(main())
