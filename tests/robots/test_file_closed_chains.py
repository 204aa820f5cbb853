"""from_mjcf, check: closed chains (equality constraints) and tendons are refused."""

import pytest

from passive_last_joint import robots


def test_an_equality_constraint_is_refused(xml):
    more = '<equality><connect name="loop" body1="b3" body2="world" anchor="0.3 0 0"/></equality>'
    with pytest.raises(ValueError, match=r"^equality constraint 'loop': a closed chain"):
        robots.from_mjcf(xml(more=more))


def test_a_tendon_is_refused(xml):
    more = '<tendon><fixed name="couple"><joint joint="j1" coef="1"/><joint joint="j2" coef="-1"/></fixed></tendon>'
    with pytest.raises(ValueError, match=r"^tendon 'couple': tendons are not part of the library's model$"):
        robots.from_mjcf(xml(more=more))
