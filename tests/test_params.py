import math

import pytest

from analytic.errors import InvalidInputError
from analytic.params import TABLE_1, Parameters


def test_table_1_values():
    assert (TABLE_1.disc_mass, TABLE_1.radius, TABLE_1.point_mass, TABLE_1.gravity) == (
        10.0,
        0.3,
        5.0,
        9.81,
    )
    assert TABLE_1.critical_speed == pytest.approx(1.21, abs=0.005)  # eq. (28)


@pytest.mark.parametrize("name", ["disc_mass", "radius", "point_mass", "gravity"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, "x"])
def test_invalid_parameters_are_named(name, bad):
    with pytest.raises(InvalidInputError, match=name) as e:
        Parameters(**{name: bad})
    assert "positive finite" in str(e.value)


def test_parameters_are_frozen():
    with pytest.raises(AttributeError):
        TABLE_1.radius = 1.0  # type: ignore[misc]
