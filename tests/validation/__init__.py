"""The paper's claims that a simulation can check, one test each, named after the equation or figure.

``pytest tests/validation`` runs them at CI size (tolerances from error bars, stated in each file);
``pytest tests/validation --full -m "slow or not slow"`` at full size (larger ensembles, wider silos).

Here:

* ``exptail`` — P(u) deep in the silo is the Gamma law of parameter N, approached as 1/√d
  (test_exptail_gamma_law.py);
* bounded q — the tail exponent β = log N / log(N q_M) of the mean-field fixed point
  (test_bounded_q_tail.py);
* bounded q, far tail — the local exponent d ln(-ln S)/d ln u deep in the silo falls with depth onto the
  mean field's, which approaches β only as 1/ln S (test_bounded_q_far_tail.py; GPU size with --full);
* ``power`` q — P(u) ~ u^(Nγ-1) at small u (test_small_w_power_law.py);
* centroid wandering ⟨[x]²⟩ ∝ t^(1/2), exact lattice value (test_centroid_wandering.py);
* ``CFC``/``CSC`` (figures ``CFCfig``, ``CSCfig``) — the scalar correlation is structureless and its
  length grows as √t (test_scalar_correlation_CFC_CSC.py);
* ``Cvectfig`` — the tensorial correlation's second peak at x = 2c_R·t
  (test_tensorial_correlation_peak.py);
* ``his3``/``his4`` — the double-scalar P(σzz), P(σxz) (test_double_scalar_his3_his4.py);
* ``histo3leg`` — heavy tail at p_M = 1, faster than Gaussian at p_M = 0.5 (test_histo3leg_tails.py).

Claims checked beside the model they belong to (exact or deterministic, so they need no --full size):
the averaged response is G0 (eq. ``realG0``: tests/test_response_Q2.py); the two δ peaks at ±c0·t
without disorder and force conservation (tests/tensorial/, tests/characteristics/); the random
symmetric model's negative averaged response with peaks inside the cone (figure ``green``:
tests/tensorial/test_random_symmetric_response.py); the sandpile profile and dip (eqs. ``eps``,
``epe``, figure ``pep``: tests/piles/test_pile_eps_epe.py); the tail exponent with restarts
t_D = 10a (section ``numerics``: tests/characteristics/test_tail_exponent_td10.py); the closed forms
themselves against independent evaluations (tests/theory/); the figures' content
(tests/test_report.py), including the simulated ``Gwdfig``/``Gsdfig`` (the random symmetric model's
averaged response against eqs. ``Gvw``/``Pvs`` and against its own second-order lattice response) and
``Cvectfig`` (the three-leg correlation against the exact lattice covariance, second peak at 2c·t).
"""
