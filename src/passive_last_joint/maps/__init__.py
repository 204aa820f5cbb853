"""Layer 2, numeric maps: functions lambdified from the derivations, vectorised or scalar.

- :mod:`.flat`: robot + compensator state <-> flat coordinates (13)-(23), rho (20), A and b, the
  inversion (21) and the feedback (15);
- :mod:`.septic`: the coefficients (25) and their time derivatives, evaluated by Horner's rule;
- :mod:`.generated`: the 3R arm's composed functions (torques by (10) + (8) or (7) + (8), forward
  dynamics, the whole closed loop), generated once per process or loaded from the disk cache.
"""
