"""The decorators of the compiled kernels, with the options every kernel shares.

The small helpers of the row loops (3×3 and 4×4 products, exp, norms) are inlined
(``inline``): called, each passed its arrays as reference-counted structures, which took
about half the time of the forward kinematics.  Array slices are copied by loops, not by
slice assignment, whose error messages compile numba's string machinery (seconds at first
use).
``error_model="numpy"``: a division by zero gives IEEE's inf or NaN, as numpy does, instead
of a check before every division.
"""

import numba as nb

jit = nb.njit(cache=True, nogil=True, error_model="numpy")
inline = nb.njit(cache=True, nogil=True, error_model="numpy", inline="always")  # helpers of the row loops
