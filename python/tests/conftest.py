import numpy as np
import pytest

import ezr

G = 9.81
UNSYM = [[5.2, -0.35, 0.42], [-0.35, 4.9, -0.28], [0.42, -0.28, 1.1]]
SYM = np.diag([5.2, 4.9, 1.1])


@pytest.fixture
def unsym():
    return ezr.RigidBody(60.0, UNSYM)


@pytest.fixture
def sym():
    return ezr.RigidBody(60.0, SYM)


@pytest.fixture
def point_mass():
    return ezr.RigidBody(60.0, np.zeros((3, 3)))
