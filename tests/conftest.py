import numpy as np
import pytest

from vic.model.wam import build_model


@pytest.fixture(scope="session")
def model():
    return build_model()


@pytest.fixture(scope="session")
def random_configs(model):
    """120 configurations drawn uniformly within the joint limits (seeded)."""
    rng = np.random.default_rng(20261212)
    return rng.uniform(model.lower, model.upper, size=(120, 7))
