"""The real-time iteration's CasADi functions and their zero-copy numpy wiring.

``residual_jacobian_function`` builds the single-shooting map from (x0, U, reference) to the
weighted state residuals, the bounded predicted states (roll/pitch, body rates) and their
Jacobians with respect to the 20 x 4 input blocks. The sensitivities are propagated forward,
``S_{k+1} = A_k S_k + B_k E_k``, in an MX graph that calls a small SX step function 50 times;
MX keeps the block-lower-triangular sparsity of ``S``. ``BoundFunction`` writes the outputs
straight into preallocated numpy arrays through ``Function.buffer()`` (no DM conversion).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from controllers.model import NU
from controllers.nmpc.problem import NREF, TrackingOCP


def residual_jacobian_function(
    ocp: TrackingOCP, step: ca.Function, *, with_jacobian: bool = True
) -> ca.Function:
    """MX function ``nmpc_rti(x0, U, ref) -> (r, J[, c, Jc])``, rows = weighted residuals.

    Args:
        ocp: The OCP's numbers.
        step: ``casadi_step`` output, (x, u) -> (x_next, A, B).
        with_jacobian: False gives ``nmpc_rti_r(x0, U, ref) -> (r[, c])``, for the line search.

    Returns:
        Function with inputs x0 (``ocp.nx``: 12, or 16 with thrust states), U (4 x Nc), ref
        (9 x N+1) (and d (3), the force disturbance, with ``ocp.offset_free``) and outputs
        r (m) and J
        (m x 4 Nc, dense), where m = 9 (N - 1), plus 9 if the terminal weight is positive.
        With state bounds (``ocp.bounded_states``) also c, the bounded components of x_1..x_N
        stacked step by step (``ocp.bound_rows``), and ``Jc^T`` (4 Nc x rows, dense): CasADi's
        column-major storage of ``Jc^T`` is ``Jc`` row-major, the layout daqp wants for A.
        Without bounds the function is the unconstrained one, bit for bit.
    """
    n, nc = ocp.horizon, ocp.control_horizon
    nx = ocp.nx
    x0 = ca.MX.sym("x0", nx)
    u = ca.MX.sym("U", NU, nc)
    ref = ca.MX.sym("ref", NREF, n + 1)
    # Offset-free: the force disturbance is one more input, held over the horizon.
    force = [ca.MX.sym("d", 3)] if ocp.offset_free else []
    xk, sens = x0, ca.MX(nx, NU * nc)
    idx = list(ocp.bounded_states)
    res, jac, con, con_jac = [], [], [], []
    for k in range(n):
        j = ocp.block_of_stage(k)
        if with_jacobian:
            xk, a, b = step(xk, u[:, j], *force)
            placed = ca.horzcat(ca.MX(nx, NU * j), b, ca.MX(nx, NU * (nc - 1 - j)))
            sens = ca.mtimes(a, sens) + placed
        else:
            xk = step(xk, u[:, j], *force)
        w = np.sqrt(ocp.stage_weight(k + 1)) * ocp.sqrt_q
        if w.any():
            w = ca.DM(w)
            res.append(w * (xk[:NREF] - ref[:, k + 1]))
            if with_jacobian:
                jac.append(w * sens[:NREF, :])
        if idx:
            con.append(xk[idx])
            if with_jacobian:
                con_jac.append(sens[idx, :])
    return _function(with_jacobian, [x0, u, ref, *force], res, jac, con, con_jac)


def _function(with_jacobian: bool, inputs: list[ca.MX], *parts: list[ca.MX]) -> ca.Function:
    """Stack the per-step pieces into the outputs r, J, c, Jc^T (those that exist)."""
    res, jac, con, con_jac = (ca.vertcat(*part) for part in parts)
    outputs, out_names = [res], ["r"]
    if with_jacobian:
        outputs.append(ca.densify(jac))
        out_names.append("J")
    if con.numel():
        outputs.append(con)
        out_names.append("c")
        if with_jacobian:
            outputs.append(ca.densify(con_jac.T))
            out_names.append("Jc_T")
    name = "nmpc_rti" if with_jacobian else "nmpc_rti_r"
    in_names = ["x0", "U", "ref", "d"][: len(inputs)]
    return ca.Function(name, inputs, outputs, in_names, out_names)


class BoundFunction:
    """A (compiled) function wired to preallocated numpy arrays through ``Function.buffer()``.

    Vector outputs are 1-D arrays; a matrix output of shape (m, n) is stored column-major by
    CasADi, so its array is the same memory read row-major: the transpose, shape (n, m).
    ``out[name]`` gives an output by its CasADi name; ``targets`` may supply the array of an
    output (C-contiguous, that shape), e.g. a slice of a larger matrix the result belongs in.
    """

    def __init__(
        self,
        fn: ca.Function,
        inputs: tuple[np.ndarray, ...],
        targets: dict[str, np.ndarray] | None = None,
    ) -> None:
        self.fn = fn
        self.out: dict[str, np.ndarray] = {}
        targets = targets or {}
        for i in range(fn.n_out()):
            rows, cols = fn.size1_out(i), fn.size2_out(i)
            shape = (rows,) if cols == 1 else (cols, rows)
            name = fn.name_out(i)
            arr = targets.get(name)
            if arr is None:
                arr = np.zeros(shape)
            elif arr.shape != shape or not arr.flags.c_contiguous:
                raise ValueError(f"output '{name}' needs a C-contiguous {shape} array")
            self.out[name] = arr
        self.buffer, self.trigger = fn.buffer()
        for i, arr in enumerate(inputs):
            self.buffer.set_arg(i, memoryview(arr))
        for i, arr in enumerate(self.out.values()):
            self.buffer.set_res(i, memoryview(arr))
