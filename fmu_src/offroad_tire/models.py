"""Choose a tire model by name; every model has the interface of ``transient.TransientTire``.

    step(inputs: WheelInputs, dt, *, commit=True) -> TransientResult
    set_soil(soil), state, to_data() / from_data(data), tire, name

``make_tire_model("stiremod", tire, soil, surface="sti_p185_70r13_paved")`` etc. A ``bead`` with a non-zero
friction wraps the model in the tire-rim slip sub-model (seed 003), available with every model.
"""

from __future__ import annotations

from .parameters import Soil, Tire
from .rim_slip import Bead, RimSlipTire
from .sand_mf import SandMFTire
from .stiremod import StiremodTire
from .transient import TransientTire

MODELS = ("terramechanics", "stiremod", "sand_mf")


def make_tire_model(name: str, tire: Tire, soil: Soil, *, mode: str = "kinematic", low_speed: float = 0.05,
                    bead: Bead | None = None, surface: str | None = None, vertical_stiffness: float | None = None,
                    cell_size: float = 0.05, max_cells: int = 200_000):
    """The model ``name`` (one of ``MODELS``) for ``tire`` on ``soil``, optionally behind a ``bead``.

    ``surface``: the STIREMOD parameter set (catalogue name or path), STIREMOD only. ``vertical_stiffness``:
    the empirical models' tire spring (N/m; None or 0: estimated from the tire, ``empirical``).
    """
    if name == "terramechanics":
        model = TransientTire(tire, soil, mode=mode, low_speed=low_speed, cell_size=cell_size, max_cells=max_cells)
        model.name = "terramechanics"
    elif name == "stiremod":
        model = StiremodTire(tire, soil, surface=surface or "sti_p185_70r13_paved", mode=mode,
                             low_speed=low_speed, vertical_stiffness=vertical_stiffness)
    elif name == "sand_mf":
        model = SandMFTire(tire, soil, mode=mode, low_speed=low_speed, vertical_stiffness=vertical_stiffness)
    else:
        raise ValueError(f"model = {name!r}; allowed: {', '.join(repr(m) for m in MODELS)}")
    if surface is not None and name != "stiremod":
        raise ValueError(f"surface = {surface!r} applies to model 'stiremod' only, not {name!r}")
    if bead is not None and not bead.ideal:
        return RimSlipTire(model, bead)
    return model
