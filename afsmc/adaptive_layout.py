"""The declared layout of the AFSMC's packed parameter vector ``p``.

The header below, then the fuzzy grid (the centres of the n_sets sets of each of the 4
inputs, then their widths), then θ0 (2 × N) and w0 (2 × 2 × N), N = n_sets⁴ rules.
:class:`~afsmc.adaptive.AdaptiveFuzzySlidingMode` packs it by name;
:mod:`afsmc.adaptive_kernel` reads it through module-level offsets taken from it.
"""

from __future__ import annotations

from afsmc.layout import ParameterLayout

__all__ = ["AFSMC_LAYOUT", "ROWS_CONSTANT", "ROWS_MEASURED", "ROWS_PACKED"]

ROWS_PACKED = 0.0
"""``initial_rows_constant`` code: the drift norms read θ0 and w0 from ``p`` entry by entry."""
ROWS_CONSTANT = 1.0
"""Code: every row of θ0 and w0 is one value, the six values in ``initial_row_values``."""
ROWS_MEASURED = 2.0
"""Code: θ0's rows are the constants of ``initial_row_values``; w0's four rows are constants
set per run from the measured x(0) (``initial_gain = "measured"``), stored after w in the
controller's state z, not in ``p`` (whose w0 block and last four row values are then 0)."""

AFSMC_LAYOUT = ParameterLayout(
    "afsmc",
    [
        ("alpha1", 2),  # surface slope α_i1 (eq. 5)
        ("alpha2", 2),  # integral coefficient α_i2, 0 without the integral surface
        ("K", 2),  # switching gain K_i
        ("eta", 2),  # η_Δi
        ("f_max", 2),  # |f_i|max of eq. 26
        ("g_max", 4),  # |g_ij|max of eq. 26, row by row
        ("gamma", 2),  # γ_i of eq. 24, times adaptation_scale
        ("beta", 4),  # β_ij of eq. 25, row by row, times adaptation_scale
        ("blend_width", 1),  # φ of μ_ZO (eqs. 31–33)
        ("theta_bound", 1),  # M_θ
        ("w_bound", 1),  # M_w
        ("det_min", 1),  # the Ĝ guard's floor
        ("hitting", 1),  # 1.0: hitting control on
        ("blend", 1),  # a afsmc.sliding.Blend code
        ("n_sets", 1),  # fuzzy sets per input
        ("initial_rows_constant", 1),  # ROWS_PACKED, ROWS_CONSTANT or ROWS_MEASURED
        ("initial_row_values", 6),  # then those values: θ0's 2 rows, w0's 4 (else 0)
    ],
)
"""The header of the AFSMC's ``p`` (34 values); the grid, θ0 and w0 follow it.

The last two fields let the kernel compute the drift diagnostics ‖θ − θ0‖, ‖w − w0‖ from
six numbers instead of reading θ0 and w0 (30 KB at 625 rules) every sample, when every row
is constant (:data:`ROWS_CONSTANT`; the defaults: θ0 = 0, w0 ≡ Ĝ(nominal, x = 0)). The values
are the rows' own floats, so the arithmetic, and every result, is the same either way. With
``initial_gain = "measured"`` (:data:`ROWS_MEASURED`) w0 differs from run to run while ``p``
does not, so its four row values travel in the state z instead: the drift is measured from
z(0), the estimate each run actually started from."""
