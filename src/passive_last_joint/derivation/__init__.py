"""Layer 1, SymPy: every equation of the paper derived, never typed.

- :mod:`.linearization`: the CP output and the dynamic compensator, eqs. (12)-(24);
- :mod:`.boundary`: the boundary conditions of sections 5.1-5.2 from (13)-(19);
- :mod:`.septic`: the 7th-degree interpolation (25), its exact coefficient map;
- :mod:`.arm3r`: the 3R arm's equations of motion (sympy.physics.mechanics);
- :mod:`.chain`: any planar R/P chain's equations of motion;
- :mod:`.tilted_plane`: the gravity ``g0 = 9.81 cos(psi)`` of a tilted plane of motion;
- :mod:`.closed_loop`: compositions of the above (PFL (10) + (8), the closed loop) for code generation;
- :mod:`.structure`: the accessibility rank of (12), rotation about the CP, the remarks of section 6.1.

Nothing is derived at import time; each derivation is cached per process.
"""
