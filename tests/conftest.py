import os
import sys

import matplotlib
import pytest

matplotlib.use("Agg")
sys.path.insert(0, os.path.dirname(__file__))

from hypothesis import settings  # noqa: E402

settings.register_profile("ci", max_examples=200, deadline=None)
settings.register_profile("dev", max_examples=60, deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")


@pytest.fixture(scope="session")
def paper_mech():
    from thrustvec_opt import Geometry, Mechanism
    return Mechanism(Geometry.paper())


@pytest.fixture(scope="session")
def table1_mech():
    from thrustvec_opt import Geometry, Mechanism
    return Mechanism(Geometry.table1())
