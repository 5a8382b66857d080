"""Choose a tire model by name. Every model derives from ``tire_model.TireModel`` (the contract:
``step(inputs, dt, *, commit=True)``, ``state``, ``set_soil``, ``to_data`` / ``from_data``, ``tire``, ``name``,
``used_inputs``, ``uses_soil``, ``uses_surface``) and is registered in ``MODELS`` by ``register_model``.

``make_tire_model("stiremod", tire, soil, surface="sti_p185_70r13_paved")`` etc. A ``bead`` with a non-zero
friction wraps the model in the tire-rim slip sub-model (seed 003), available with every model.
"""

from __future__ import annotations

# imported for their registration, in this order: MODELS lists "terramechanics", "stiremod", "sand_mf"
from . import transient  # noqa: F401,I001
from . import stiremod  # noqa: F401
from . import sand_mf  # noqa: F401
from .parameters import Soil, Tire
from .rim_slip import Bead, RimSlipTire
from .specs import TIRE_DYNAMICS, check_choice
from .tire_model import MODELS, ModelSettings, TireModel, register_model

__all__ = ["MODELS", "TireModel", "make_tire_model", "register_model"]


def make_tire_model(name: str, tire: Tire, soil: Soil, *, mode: str = "kinematic", low_speed: float = 0.05,
                    bead: Bead | None = None, surface: str | None = None, vertical_stiffness: float | None = None,
                    cell_size: float = 0.05, max_cells: int = 200_000, tire_dynamics: str = "deflection"):
    """The model ``name`` (a key of ``MODELS``) for ``tire`` on ``soil``, optionally behind a ``bead``.

    ``surface``: the STIREMOD parameter set (catalogue name or path), models with ``uses_surface`` only.
    ``vertical_stiffness``: the empirical models' tire spring (N/m; None or 0: estimated from the tire,
    ``empirical``). ``cell_size``, ``max_cells``: the terrain memory of the terramechanics model.
    ``tire_dynamics``: "deflection" (the default: longitudinal and lateral deflection states of carcass.py, issue 14)
    or "fade" (slip lags, forces fade below ``low_speed``; kept for comparison).
    """
    check_choice("model", name, tuple(MODELS))
    check_choice("tire_dynamics", tire_dynamics, TIRE_DYNAMICS)
    cls = MODELS[name]
    model = cls.from_settings(tire, soil, ModelSettings(mode=mode, low_speed=low_speed, surface=surface,
                                                        vertical_stiffness=vertical_stiffness,
                                                        cell_size=cell_size, max_cells=max_cells,
                                                        tire_dynamics=tire_dynamics))
    model.tire_dynamics = tire_dynamics
    if surface is not None and not cls.uses_surface:
        takers = ", ".join(repr(n) for n, c in MODELS.items() if c.uses_surface)
        raise ValueError(f"surface = {surface!r} applies to model {takers} only, not {name!r}")
    if bead is not None and not bead.ideal:
        return RimSlipTire(model, bead)
    return model
