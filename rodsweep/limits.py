"""What the engine can do: one constant per physical or numerical limit, used both by the
study-file validator (:mod:`rodsweep.schema`) and by the code that would fail beyond it, so that
anything the engine cannot do is refused when the study file is read (exit 2), never as a failed
point. A leaf: imports nothing of rodsweep.
"""

#: slack 1 - L_ee/L of a pre-stressed rod: the continuation from the Euler mode is tested up to
#: 0.6 (physics.md studies 0.05..0.5; beyond ~0.6 the first-mode shape approaches self-contact)
SLACK_MAX = 0.6
#: segments of the discretization
N_MIN = 2
#: largest number of segments a study may ask for without --allow-large (memory and time grow
#: linearly; 2000 is 40x the default and ~0.5 s per simulated second)
N_MAX = 2000
#: spectral radius of generalized-alpha
RHO_INF_MIN, RHO_INF_MAX = 0.0, 1.0
#: a failed step is retried as up to 2**MAX_HALVINGS_MAX sub-steps
MAX_HALVINGS_MAX = 10
