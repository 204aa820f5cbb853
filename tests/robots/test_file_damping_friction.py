"""from_mjcf, check: damping, armature, friction loss and springs are refused, never dropped silently."""

import pytest

from passive_last_joint import robots


@pytest.mark.parametrize("attribute, what", [
    ('damping="0.1"', "damping = 0.1"), ('armature="0.02"', "armature = 0.02"),
    ('frictionloss="0.3"', "frictionloss = 0.3"), ('stiffness="5"', "stiffness = 5"),
])
@pytest.mark.parametrize("slot, joint", [("x1", "j1"), ("x3", "j3")])
def test_unmodelled_joint_terms_are_refused(xml, attribute, what, slot, joint):
    with pytest.raises(ValueError, match=rf"^joint '{joint}': {what} is not part of the library's model"):
        robots.from_mjcf(xml(**{slot: attribute}))
