"""``python -m thrustvec_opt.cli``: same as the ``thrustvec`` console script."""
import sys

from . import main

sys.exit(main())
