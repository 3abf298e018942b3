"""Closed forms of Claudin, Bouchaud, Cates & Wittmer (1998), "Models of
stress fluctuations in granular media", for checking the simulations.

Modules (equation labels refer to the paper's LaTeX source; :mod:`.equations` maps them to
the published numbers, table in ``grainstress/paper/EQUATIONS.md``):

* :mod:`.equations`   -- label -> equation number in Phys. Rev. E 57, 4441; ``cite``.
* :mod:`.scalar`      -- section 2: ``exptail``, tail exponents, ``realG0``,
                          the exact lattice kernel (``Q2``), ``Dchapeau``.
* :mod:`.meanfield`   -- numerical fixed point of the recursion ``recu``.
* :mod:`.pile`        -- biased scalar model in a sandpile, ``eps``/``epe``.
* :mod:`.correlation` -- ``CFC``, ``CSC`` (and a solver of ``C1``), ``Cohv``
                          and its 3D counterpart (figure ``corr3D``).
* :mod:`.tensorial`   -- section 3-4 response: ``coeff1``, ``coeff2``,
                          ``ctes1``, ``ctes2``, ``R``, ``Gvw``, ``xipm``,
                          ``R'``, ``Pvs``, ``cas1et4``, ``cas1et4'``, eta'_R.
* :mod:`.histograms`  -- double-scalar ``his1``-``his4``.

Conventions: lattice spacing ``a`` (default 1), ``Lambda = pi / a``,
noise correlation lengths ``ell_x = a`` (``g~_x = 1``) and ``ell_t``, noise
rms ``sigma``; depth ``t`` plays the role of time.  Readings of ambiguous
passages are listed in ``NOTES.md`` next to this file.
"""
import importlib

# every closed form by the module that holds it; imported on first use (PEP 562), so that importing one
# module of the package (the 2+1-D stability check imports .tensorial3d) does not import scipy.stats
_EXPORTS = {
    "correlation": ("B_constant_overload", "B_random_overload", "B_tensorial_2d", "B_tensorial_3d", "C1Solution",
                    "C_tensorial_3d", "a0_random_overload", "b0_constant_overload", "solve_C1"),
    "histograms": ("P_sxz", "P_szz", "his3", "his4"),
    "meanfield": ("mean_field_fixed_point", "mean_field_log_mgf", "mean_field_population", "q_quadrature"),
    "pile": ("EpeSolution", "center_weight_large_t", "epe_center_weight", "pile_profile_eps", "solve_epe"),
    "scalar": ("D_R", "G0", "alpha_binary_q", "alpha_small_w", "beta_tail", "lattice_D0", "lattice_G0",
               "lattice_G0_edgeworth", "pstar_exptail", "pstar_logpdf", "pstar_pdf"),
    "tensorial": ("R_critical_k", "R_critical_x", "R_k", "R_shear_k", "R_shear_x", "R_x", "Renormalised",
                  "alpha_dispersion", "beta_damping", "cR2", "eta_prime_0_for_symmetric", "eta_prime_R",
                  "gamma_critical", "gamma_damping", "lambda_critical", "mu_model_gamma", "mu_model_R_k",
                  "mu_model_R_shear_k", "mu_model_R_shear_x", "mu_model_R_x", "renormalised", "sigma_c", "xi_pm"),
}
_WHERE = {name: module for module, names in _EXPORTS.items() for name in names}
__all__ = sorted(_WHERE)


def __getattr__(name: str):
    module = _WHERE.get(name)
    if module is None:
        raise AttributeError(f"module 'grainstress.theory' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"grainstress.theory.{module}"), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
