"""Lattice geometry of the N-leg q-model, in column spacings.

Leg k of a grain in row t reaches column i + offset(k, t) of row t+1:

* odd N: offset = k - (N-1)/2 (children centred below the parent);
* even N: offset = k - N/2 + (t mod 2): rows are staggered by half a column
  (figure ``liufig`` for N = 2), so that the physical displacement of leg k
  is always k - (N-1)/2.

>>> [leg_offset(k, 2, 0) for k in range(2)], [leg_offset(k, 2, 1) for k in range(2)]
([-1, 0], [0, 1])
>>> [leg_offset(k, 3, 5) for k in range(3)]
[-1, 0, 1]
>>> row_shift(2, 1), row_shift(3, 1)
(0.5, 0.0)
"""


def leg_offset(k, n_legs, t):
    """Column offset of leg k from a parent in row t (0-based)."""
    stagger = (t % 2) * (1 - n_legs % 2)
    return k - n_legs // 2 + stagger


def row_shift(n_legs, t):
    """Physical x of column i in row t is i + row_shift (half a column on odd rows, even N)."""
    return 0.5 * (t % 2) * (1 - n_legs % 2)


def step_variance(n_legs):
    """Variance of one leg displacement for q = 1/N: (N² - 1)/12 column spacings² per row."""
    return (n_legs * n_legs - 1) / 12.0
