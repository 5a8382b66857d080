"""Steady operating points in arrays: one tire on one soil, any broadcastable combination of inputs, one call.

    from offroad_tire import SteadyTire, load_soil, load_tire
    from offroad_tire.batch import steady_batch
    model = SteadyTire(load_tire("contitrac_suv_p265_70r17"), load_soil("dry_sand_seed000"))
    out = steady_batch(model, load=[[2000.0], [6000.0]], slip_ratio=np.linspace(-0.5, 0.5, 11))
    out["Fx"].shape   # (2, 11)

Each point gives the single-point API's numbers (``SteadyTire.at_load`` or ``at_height`` with an
``OperatingPoint``): with the compiled core (native.py) all points go to load_solve.c's batch_solve_kernel in one
call, which runs the single-point solves point by point; without it, each point is a single-point call. A point
depends on nothing but its own inputs (no warm start from a neighbour), which is also what lets a study split the
points over processes and machines and still get the same dataset. A point the model cannot evaluate (a load it
cannot carry, a pose below its range) gives NaN outputs and its ValueError message (from the single-point API) in
``error``; every other point is unaffected.

Pass p of a multi-pass study is the p-th identical wheel in the same rut (seed 000 multi-pass, ref. 2.4): pass 1
meets virgin soil, pass p meets the soil compacted to the deepest sinkage of passes 1 .. p-1 (as the FMU's
terrain memory records it, transient.py).
"""

from __future__ import annotations

import math

import numpy as np

from .contact import ContactState, contact_fields, lateral_slip_from_angle
from .native import POSE_OUTPUTS, law_array
from .specs import OPERATING_POINT_SPECS
from .steady import OperatingPoint, SteadyTire

# output name -> (unit, description); every float field of ContactState plus two ratios users plot
OUTPUTS: dict[str, tuple[str, str]] = {
    "Fx": ("N", "drawbar pull, W frame x (gross traction - compaction resistance)"),
    "Fy": ("N", "lateral force, W frame y"),
    "Fz": ("N", "vertical force on the wheel, up positive"),
    "Mx": ("N m", "overturning moment"),
    "My": ("N m", "moment of the soil forces about the axle (-driving torque)"),
    "Mz": ("N m", "moment about the vertical through the wheel centre"),
    "sinkage": ("m", "deepest point of the tire below the undisturbed surface"),
    "entry_angle": ("rad", "entry angle theta_f"),
    "exit_angle": ("rad", "exit angle theta_r"),
    "contact_length": ("m", "horizontal length of the contact patch"),
    "deflection": ("m", "tire deflection, 0 for the rigid wheel"),
    "flexible": ("1", "1 where the flexible-tire branch applies, 0 rigid"),
    "gross_traction": ("N", "gross traction"),
    "compaction_resistance": ("N", "compaction (motion) resistance, part of Fx"),
    "bulldozing_force": ("N", "lateral bulldozing force, part of Fy"),
    "driving_torque": ("N m", "axle torque this slip needs"),
    "rut_surface": ("m", "depth of the surface the tire met (0 virgin soil)"),
    "drawbar_pull_ratio": ("1", "DP/W = Fx / Fz"),
    "lateral_force_ratio": ("1", "Fy / Fz"),
}
_FIELDS = [name for name in OUTPUTS if name not in ("drawbar_pull_ratio", "lateral_force_ratio")]


def _row(state: ContactState) -> list[float]:
    values = [float(getattr(state, name)) for name in _FIELDS]
    fz = state.Fz
    return values + ([state.Fx / fz, state.Fy / fz] if fz > 0.0 else [math.nan, math.nan])


def steady_batch(model: SteadyTire, *, load=None, hub_height=None, slip_ratio=0.0, slip_angle=0.0,
                 inflation_pressure=None, passes=1) -> dict[str, np.ndarray]:
    """Outputs (``OUTPUTS``, SI) at every point of the broadcast of the inputs, plus ``error`` ("" where fine).

    Give exactly one of ``load`` (N, load pose: the sinkage is solved) or ``hub_height`` (m, kinematic pose).
    ``slip_ratio`` (Wong, -1..1), ``slip_angle`` (rad), ``inflation_pressure`` (Pa; None = the tire file's value),
    ``passes`` (integer >= 1, see the module text). Inputs outside the API's ranges are per-point errors, not
    exceptions, so one bad corner does not lose a map; a wrong call (both or neither pose, non-integer pass)
    raises ValueError.
    """
    if (load is None) == (hub_height is None):
        raise ValueError("give exactly one of load (N) or hub_height (m)")
    pose = np.asarray(load if hub_height is None else hub_height, dtype=float)
    p_i = np.asarray(np.nan if inflation_pressure is None else inflation_pressure, dtype=float)
    if inflation_pressure is not None and np.isnan(p_i).any():
        raise ValueError("inflation_pressure: NaN is not a pressure (give None for the tire file's value)")
    pass_number = np.asarray(passes)
    if pass_number.dtype.kind not in "iu" or (pass_number < 1).any() or (pass_number > 1000).any():
        raise ValueError(f"passes = {passes!r}: integers in the allowed range [1, 1000] expected")
    arrays = np.broadcast_arrays(pose, np.asarray(slip_ratio, dtype=float), np.asarray(slip_angle, dtype=float),
                                 p_i, pass_number)
    shape = arrays[0].shape
    flat = [a.ravel() for a in arrays]
    values = np.full((len(flat[0]), len(OUTPUTS)), np.nan)
    error = np.full(len(flat[0]), "", dtype=object)
    single = np.arange(len(flat[0]))
    if model._native is not None:
        single = _compiled_points(model, load is not None, flat, values)
    _single_points(model, load is not None, flat, single, values, error)
    out = {name: values[:, k].reshape(shape) for k, name in enumerate(OUTPUTS)}
    out["error"] = error.reshape(shape)
    return out


def _single_points(model: SteadyTire, by_load: bool, flat, indices, values, error) -> None:
    """Points ``indices`` by the single-point API, each pass chain once."""
    at = model.at_load if by_load else model.at_height
    chains: dict[tuple, list] = {}  # (pose, s, alpha, p_i) -> results of passes 1, 2, ...
    for i in indices:
        x, s, alpha, p, n = (a[i] for a in flat)
        key = (float(x), float(s), float(alpha), float(p))
        chain = chains.setdefault(key, [])
        inflation = None if math.isnan(key[3]) else key[3]
        while len(chain) < n and not (chain and isinstance(chain[-1], str)):
            memory = max((c.sinkage for c in chain), default=0.0)
            try:
                chain.append(at(key[0], OperatingPoint(key[1], key[2], memory, inflation)))
            except ValueError as exc:
                chain.append(f"pass {len(chain) + 1}: {exc}" if len(chain) else str(exc))
        last = chain[int(n) - 1] if len(chain) >= n else chain[-1]
        if isinstance(last, str):
            error[i] = last
        else:
            values[i] = _row(last)


def _inside(x: np.ndarray, name: str) -> np.ndarray:
    spec = OPERATING_POINT_SPECS[name]
    return np.isfinite(x) & (x >= spec.low) & (x <= spec.high)


def _compiled_points(model: SteadyTire, by_load: bool, flat, values) -> np.ndarray:
    """The points inside the API's ranges in batch_kernel calls (one per pass); returns the indices left to the
    single-point API: out of range (its error message), zero load, or failed in the kernel."""
    pose, slip, alpha, p_i, passes = flat
    fast = _inside(pose, "load" if by_load else "hub_height") & _inside(slip, "slip_ratio")
    fast &= _inside(alpha, "slip_angle") & (np.isnan(p_i) | _inside(p_i, "inflation_pressure"))
    if by_load:
        fast &= pose != 0.0  # no load: the single-point API's pose above the ground
    idx = np.flatnonzero(fast)
    count = len(idx)
    pose, slip, alpha, passes = pose[idx], slip[idx], alpha[idx], passes[idx]
    inflation = np.where(np.isnan(p_i[idx]), model.tire.inflation_pressure, p_i[idx])
    # a map repeats each (slip, slip angle) over every load: one lateral slip per distinct pair
    first, inverse = _distinct_rows(slip, alpha)
    lateral = np.array([lateral_slip_from_angle(a, b) for a, b in zip(slip[first].tolist(), alpha[first].tolist())],
                       dtype=float)[inverse]
    memory, failed = np.zeros(count), np.zeros(count, dtype=bool)
    result = np.zeros((count, POSE_OUTPUTS))
    rut = np.zeros(count)
    laws: dict[tuple, tuple] = {}  # (s, alpha, memory) -> (law values, surface); the law depends on nothing else
    contact = model.contact
    for number in range(1, int(passes.max(initial=0)) + 1):
        run = np.flatnonzero((passes >= number) & ~failed)
        if number > 1:  # pass p meets the deepest sinkage of passes 1 .. p-1; beyond the API's range: single-point
            failed[run[~_inside(memory[run], "memory_sinkage")]] = True
            run = run[~failed[run]]
        # the law of each distinct (s, alpha, memory) of this pass, looked up in order of first appearance
        first, inverse = _distinct_rows(slip[run], alpha[run], memory[run])
        rows = []
        for i in run[first].tolist():
            key = (slip[i], alpha[i], memory[i])
            if key not in laws:
                law = contact.pressure_law(slip[i], memory[i], lateral[i])
                laws[key] = (tuple(law_array(law)), contact.pressure_law(slip[i], memory[i]).rut_surface)
            rows.append(laws[key])
        law_values = np.array([r[0] for r in rows], dtype=float).reshape(-1, 6)[inverse]
        surface = np.array([r[1] for r in rows], dtype=float)[inverse]
        out, status = np.zeros((len(run), POSE_OUTPUTS)), np.zeros(len(run), dtype=np.intc)
        arrays = [np.ascontiguousarray(a, dtype=float) for a in
                  (law_values, slip[run], lateral[run], inflation[run], pose[run], surface)]
        model._native.batch_solve_kernel(model._model, contact._u_c, contact._w_c, contact._nodes, model._coarse_rule,
                                         int(by_load), len(run), *(a.ctypes.data for a in arrays), out.ctypes.data,
                                         status.ctypes.data)
        failed[run[status != 0]] = True
        done = status == 0
        run, out = run[done], out[done]
        result[run], rut[run] = out, law_values[done, 3]
        memory[run] = np.maximum(memory[run], _sinkage(model, out))
    good = ~failed
    values[idx[good]] = _rows(model, result[good], rut[good])
    return np.concatenate([np.flatnonzero(~fast), idx[failed]])


def _distinct_rows(*columns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(first, inverse) of the rows of ``columns`` by their bytes (0.0 and -0.0 apart, as the single-point API
    sees them): ``first`` the index of each distinct row's first appearance, ascending; row i is distinct row
    ``inverse[i]``."""
    if len(columns[0]) == 0:
        return np.zeros(0, dtype=np.intp), np.zeros(0, dtype=np.intp)
    rows = np.ascontiguousarray(np.column_stack(columns))
    keys = rows.view(np.dtype((np.void, rows.dtype.itemsize * rows.shape[1]))).ravel()
    _, first, inverse = np.unique(keys, return_index=True, return_inverse=True)
    order = np.argsort(first)  # distinct rows numbered by first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return first[order], rank[inverse.ravel()]


def _sinkage(model: SteadyTire, out: np.ndarray) -> np.ndarray:
    """ContactState.sinkage of kernel outputs (airborne: the gap below the flat, as ContactModel._airborne)."""
    R = model.tire.unloaded_radius
    hub, deflection, theta_f = out[:, -3], out[:, -2], out[:, -1]
    fields = contact_fields(out[:, :-3].T, hub, deflection, R, model.tire.lateral_compliance)
    return np.where(theta_f > 0.0, fields[5], np.maximum(R - deflection - hub, 0.0))


def _rows(model: SteadyTire, out: np.ndarray, rut: np.ndarray) -> np.ndarray:
    """``OUTPUTS`` columns of kernel outputs, the values ``_row`` takes from the single-point ContactState."""
    hub, deflection, theta_f = out[:, -3], out[:, -2], out[:, -1]
    v = out[:, :-3].T
    Fx, Fy, Mx, My, Mz, _, contact_length, _, _ = contact_fields(v, hub, deflection, model.tire.unloaded_radius,
                                                                 model.tire.lateral_compliance)
    Fz = v[2]
    with np.errstate(divide="ignore", invalid="ignore"):
        dp, fy = np.where(Fz > 0.0, Fx / Fz, np.nan), np.where(Fz > 0.0, Fy / Fz, np.nan)
    columns = {"Fx": Fx, "Fy": Fy, "Fz": Fz, "Mx": Mx, "My": My, "Mz": Mz, "sinkage": _sinkage(model, out),
               "entry_angle": theta_f, "exit_angle": v[12], "contact_length": contact_length, "deflection": deflection,
               "flexible": (deflection > 0.0).astype(float), "gross_traction": v[0], "compaction_resistance": v[1],
               "bulldozing_force": v[7], "driving_torque": v[3], "rut_surface": rut, "drawbar_pull_ratio": dp,
               "lateral_force_ratio": fy}
    return np.column_stack([columns[name] for name in OUTPUTS])
