"""The numba copy of the generated closed loop computes what the lambdified one computes."""

import numpy as np

from passive_last_joint.maps import compiled
from passive_last_joint.maps.generated import closed_loop_function, open_loop_functions
from passive_last_joint.simulation.batch import compiled_kernel


def test_source_is_the_lambdified_source():
    text = compiled.numba_source("# --- plain bindings\nx = 1\n# --- end of plain bindings ---\n")
    assert "def closed_loop(" in text and "def forward_dynamics(" in text
    assert "x = 1" not in text and "_lambdifygenerated" not in text


def test_compiled_functions_agree_with_lambdified():
    m = compiled_kernel()
    loop, forward = closed_loop_function(), open_loop_functions()[2]
    rng = np.random.default_rng(0)
    for _ in range(20):
        z = rng.uniform(-1, 1, 8) + np.array([0, -1.5, 0, 0, 0, 0, 0.5, 0])     # elbow away from sin q2 = 0
        yd = rng.uniform(-1, 1, 10)
        fixed = (8.0, 24.0, 32.0, 16.0, 2 / 3, 1.5, 1.5, 1.0, 10.0, 5.0, 1.0, 9.81, 1.5, 1.5, 1.1, 9.0, 5.5, 1.2, 9.81)
        args = (*z, *yd, *fixed)
        a, b = np.array(m.closed_loop(*args)), np.array(loop(*args))
        assert np.allclose(a, b, rtol=1e-12, atol=1e-12)
        fa = (*z[:6], 3.0, -1.0, 1.5, 1.5, 1.1, 9.0, 5.5, 1.2, 9.81)
        assert np.allclose(m.forward_dynamics(*fa), forward(*fa), rtol=1e-12, atol=1e-12)
