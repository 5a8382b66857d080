"""A table-driven FMI 2.0 co-simulation slave over pythonfmu 0.7.0, knowing nothing of tires.

``TableSlave`` registers one FMU variable per ``Variable`` row of its class attribute ``VARIABLES`` and owns what
every slave needs at the FMI boundary: typed fmi2Get*/fmi2Set* with the declared ranges checked, the call order
(fixed parameters, initialisation, doStep, terminate), outputs in Initialization Mode, ``last_message`` and the
FMU state blob as JSON. A subclass (the binding, ``OffroadTire``) supplies five hooks: ``initialise``,
``evaluate``, ``preview``, ``model_data``/``restore_model_data`` and optionally ``range_problem``/``value_set``.

Each workaround for pythonfmu 0.7.0 is marked ``WORKAROUND (pythonfmu 0.7.0)`` with what it works around.
"""

from __future__ import annotations

import json
import math
from typing import NamedTuple

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability
from pythonfmu.enums import Fmi2Initial, Fmi2Status
from pythonfmu.variables import Boolean, Integer, Real, String


class Variable(NamedTuple):
    """One FMU variable. ``target``: the physics field it feeds or reads (the binding's business, shown in the
    docs); ``low``/``high``: the declared min/max (None: unbounded, finite still required)."""

    name: str
    type: str  # Real, Integer, Boolean, String
    causality: str  # input, output, parameter
    variability: str  # continuous, discrete, fixed, tunable
    unit: str | None
    low: float | None
    high: float | None
    start: object  # None for outputs
    description: str
    target: str | None = None


KINDS = {"Real": Real, "Integer": Integer, "Boolean": Boolean, "String": String}
CAST = {"Real": float, "Integer": int, "Boolean": bool, "String": str}
_CAUSALITY = {"input": Fmi2Causality.input, "output": Fmi2Causality.output, "parameter": Fmi2Causality.parameter}
_VARIABILITY = {"continuous": Fmi2Variability.continuous, "discrete": Fmi2Variability.discrete,
                "fixed": Fmi2Variability.fixed, "tunable": Fmi2Variability.tunable}


def number(value) -> str:
    return f"{value:g}"


def range_problem(var: Variable, value) -> str | None:
    """What is wrong with ``value`` for the numeric input or parameter ``var`` (its declared range), or None."""
    low = -math.inf if var.low is None else var.low
    high = math.inf if var.high is None else var.high
    if low <= value <= high and value - value == 0:  # NaN fails the first, +-inf the second
        return None
    what = "is not finite" if not math.isfinite(value) else \
        f"is outside the allowed range [{number(low)}, {number(high)}] {var.unit or ''}".rstrip()
    return f"{var.causality} {var.name} = {value!r} {what}"


class FmuError(Exception):
    """A rejected request; the message has already been logged."""


# WORKAROUND (pythonfmu 0.7.0): an exception escaping into its C++ layer becomes a failed call (fmi2Error in our
# build, build_scripts/elf_status.py) and, on the way, drops one reference to the slave, its class and its log
# queue that the instance destructor drops again (a use-after-free that crashed hosts at fmi2FreeInstance). A
# deliberate failure first parks one extra reference to each here; everything else is caught inside the slave.
_FAILED: list = []


class TableSlave(Fmi2Slave):
    """Registers ``VARIABLES`` and enforces the FMI boundary; the subclass computes."""

    VARIABLES: tuple[Variable, ...] = ()
    STATE_FORMAT = "TableSlave-state"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.values: dict[str, object] = {}
        self.initialised = False
        self.terminated = False
        self._preview_valid = False
        self._rows = {var.name: var for var in self.VARIABLES}
        self._tables: dict = {}  # pythonfmu variable kind -> {value reference: (variable, row)}: _entries
        for var in self.VARIABLES:
            self.values[var.name] = CAST[var.type](var.start) if var.start is not None else CAST[var.type]()
            # WORKAROUND (pythonfmu 0.7.0): parameters need initial="exact" or pythonfmu writes "calculated"
            extra = {"initial": Fmi2Initial.exact} if var.causality == "parameter" else {}
            self.register_variable(KINDS[var.type](var.name, causality=_CAUSALITY[var.causality],
                                                   variability=_VARIABILITY[var.variability],
                                                   description=var.description, getter=self._getter(var.name),
                                                   setter=self._setter(var.name, CAST[var.type]), **extra),
                                   nested=False)

    # --- hooks for the subclass ------------------------------------------------------------------
    def initialise(self) -> None:
        """fmi2ExitInitializationMode: build the model from ``values``; raise ValueError on a bad request."""

    def evaluate(self, dt: float) -> None:
        """One communication step of ``dt`` s: update the outputs in ``values`` or raise (the step is discarded,
        and the model must be left as it was)."""

    def preview(self) -> None:
        """Initialization Mode: the outputs in ``values`` from the current inputs, without keeping a model."""

    def model_data(self):
        return None

    def restore_model_data(self, data) -> None:
        """Restore the model from ``model_data()``'s result; raise and leave the model as it was if bad."""

    def check_value(self, var: Variable, value, values: dict) -> str | None:
        """What is wrong with ``value`` for ``var`` among the other ``values`` (None: fine). Default: its declared
        range."""
        return range_problem(var, value) if var.type in ("Real", "Integer") else None

    def value_set(self, name: str) -> None:
        """Called after a host set ``name`` (after the whole call was accepted)."""

    def fast_set_names(self) -> frozenset:
        """Real and Integer inputs whose ``check_value`` is their declared range and nothing else: candidates for
        the native boundary's fast fmi2SetReal / fmi2SetInteger (``fast_table``). Default: every Real and Integer
        input (``check_value``'s default)."""
        return frozenset(var.name for var in self.VARIABLES if var.type in ("Real", "Integer")
                         and var.causality == "input")

    def fast_set_allowed(self, name: str) -> bool:
        """Whether a set of the candidate ``name`` may now bypass ``_set``: only where ``value_set(name)`` would
        do nothing (the fast path calls no hook). Asked again after initialisation, a state restore and each set of
        ``name`` itself, so the answer may depend on nothing else. Default: always."""
        return True

    # --- the native boundary's fast value path (build_scripts/native/fast_values.c) ------------------
    def fast_table(self, kind: str):
        """(rows, flags) of the ``kind`` ("Real" or "Integer") variables for the FMU's C boundary: rows (value
        reference, name, low, high) of every variable of the kind, and a bytearray the C side reads: flags[i] = 1
        where a set of row i may write ``values`` directly after the range check low <= value <= high (finite),
        flags[len(rows)] = 1 where a get may read ``values`` directly. Kept current by ``_refresh_fast``."""
        refs = {var.name: vr for vr, var in self.vars.items()}
        rows = [var for var in self.VARIABLES if var.type == kind]
        candidates = self.fast_set_names()
        flags = bytearray(len(rows) + 1)
        slots = [(i, var.name) for i, var in enumerate(rows) if var.name in candidates]
        self._fast_tables = getattr(self, "_fast_tables", {})
        self._fast_tables[kind] = (flags, slots, dict((name, i) for i, name in slots))
        self._refresh_fast()
        return [(refs[var.name], var.name, -math.inf if var.low is None else float(var.low),
                 math.inf if var.high is None else float(var.high)) for var in rows], flags

    def _refresh_fast(self, names=None) -> None:
        """The flags of ``fast_table``: of the variables ``names`` only (a set changes no other's), or all."""
        for flags, all_slots, slot_of in getattr(self, "_fast_tables", {}).values():
            slots = all_slots if names is None else [(slot_of[name], name) for name in names if name in slot_of]
            for i, name in slots:  # a fixed or output row is never a candidate (fast_set_names)
                flags[i] = self.initialised and self.fast_set_allowed(name)
            # outputs in Initialization Mode come from preview(): through get_real
            flags[-1] = self.initialised or not self._in_initialisation

    # --- messages ---------------------------------------------------------------------------------
    def fail(self, message: str):
        """Log an error and reject the current FMI call (fmi2Error)."""
        self.values["last_message"] = message
        self.log(message, Fmi2Status.error)
        _FAILED.append((self, type(self), self.log_queue))
        raise FmuError(message)

    def report(self, message: str, status: Fmi2Status) -> None:
        self.values["last_message"] = message
        self.log(message, status)

    def _getter(self, name):
        return lambda: self.values[name]

    def _setter(self, name, cast):
        def set_value(value):
            self.values[name] = cast(value)
        return set_value

    # --- fmi2Set* / fmi2Get* ----------------------------------------------------------------------
    # WORKAROUND (pythonfmu 0.7.0): its own get/set raise past the slave on an unknown value reference, which crashed
    # the host later. Here a wrong or unknown reference, a value outside the declared range, a non-finite number or
    # a fixed parameter after initialisation fails the call with fmi2Error and applies no value of it.
    def set_real(self, vrs, values):
        self._set(Real, vrs, values)

    def set_integer(self, vrs, values):
        self._set(Integer, vrs, values)

    def set_boolean(self, vrs, values):
        self._set(Boolean, vrs, values)

    def set_string(self, vrs, values):
        self._set(String, vrs, values)

    def get_real(self, vrs):
        return [float(value) for value in self._get(Real, vrs, "fmi2GetReal")]

    def get_integer(self, vrs):
        return [int(value) for value in self._get(Integer, vrs, "fmi2GetInteger")]

    def get_boolean(self, vrs):
        return [bool(value) for value in self._get(Boolean, vrs, "fmi2GetBoolean")]

    def get_string(self, vrs):
        return [str(value) for value in self._get(String, vrs, "fmi2GetString")]

    def _variables(self, kind, vrs, call: str) -> list:
        found = [self.vars.get(vr) for vr in vrs]
        for vr, var in zip(vrs, found):
            if not isinstance(var, kind):
                what = "no variable" if var is None else f"{var.name}, not a {kind.__name__} variable"
                self.fail(f"{call}: value reference {vr!r} is {what}; nothing was done")
        return found

    def _entries(self, kind, vrs, call: str) -> list:
        """(pythonfmu variable, row) per value reference of a ``kind`` call, from a table made on first use: the
        per-step get/set path looks each reference up once; a bad one goes to ``_variables`` for its message."""
        table = self._tables.get(kind)
        if table is None:
            table = self._tables[kind] = {vr: (var, self._rows[var.name]) for vr, var in self.vars.items()
                                          if isinstance(var, kind)}
        try:
            return [table[vr] for vr in vrs]
        except (KeyError, TypeError):
            self._variables(kind, vrs, call)  # fails the call, naming the reference
            raise

    def _get(self, kind, vrs, call: str) -> list:
        entries = self._entries(kind, vrs, call)
        if not self.initialised and self._in_initialisation and any(  # last_message (no target) needs no model
                row.causality == "output" and row.target for _, row in entries):
            self._initial_outputs(call)
        values = self.values  # what each registered getter returns (_getter), without a call per variable
        return [values[row.name] for _, row in entries]

    def _initial_outputs(self, call: str) -> None:
        # FMI lets a master read InitialUnknowns in Initialization Mode: computed from the current inputs, again
        # after each fmi2Set*
        if self._preview_valid:
            return
        try:
            self.preview()
        except Exception as exc:
            self.fail(f"{call} in Initialization Mode: the outputs cannot be computed from these inputs: {exc}")
        self._preview_valid = True

    def _set(self, kind, vrs, values) -> None:
        call = f"fmi2Set{kind.__name__}"
        entries = self._entries(kind, vrs, call)
        for (_, row), value in zip(entries, values):
            if row.causality == "output":
                self.fail(f"{call}: {row.name} is an output: it cannot be set (no value of this call was applied)")
            if self.initialised and row.variability == "fixed":
                self.fail(f"{call}: {row.name} is a fixed parameter: it cannot be changed after initialisation "
                          f"(value {value!r} rejected; no value of this call was applied)")
            problem = self.check_value(row, value, self.values)
            if problem:
                self.fail(f"{call}: {problem}; no value of this call was applied")
        for (var, _), value in zip(entries, values):
            var.setter(value)
        self._preview_valid = False
        for _, row in entries:
            self.value_set(row.name)
        self._refresh_fast([row.name for _, row in entries])  # value_set changes what a set of its name needs

    # --- call order -----------------------------------------------------------------------------
    _in_initialisation = False

    def enter_initialization_mode(self):
        self._in_initialisation = True
        self._refresh_fast()

    def exit_initialization_mode(self):
        if self.initialised:
            self.fail("fmi2ExitInitializationMode: the instance is already initialised (fmi2Reset first)")
        try:
            self.initialise()
        except FmuError:
            raise
        except Exception as exc:  # a bad parameter or file: the instance stays uninitialised
            self.fail(f"initialisation failed: {exc}")
        self.initialised = True
        self._in_initialisation = False
        self._refresh_fast()

    def terminate(self):
        self.terminated = True

    def terminate_requested(self) -> bool:
        """The answer to fmi2GetBooleanStatus(fmi2Terminated): a discarded step never ends the run (the host may
        repair the input and step again). pythonfmu 0.7.0's binary answers true after any fmi2Discard and does
        not ask the slave; a native layer that owns the fmi2* entry points should call this."""
        return False

    def do_step(self, current_time: float, step_size: float) -> bool:
        # calls the FMI state machine forbids, and a step size no step can have: fmi2Error
        if not self.initialised:
            self.fail("fmi2DoStep before a successful fmi2ExitInitializationMode")
        if self.terminated:
            self.fail("fmi2DoStep after fmi2Terminate")
        if not (math.isfinite(step_size) and step_size >= 0.0):
            self.fail(f"fmi2DoStep: communicationStepSize = {step_size!r} s is outside the allowed range [0, inf) s")
        # WORKAROUND (pythonfmu 0.7.0): doStep can only return OK or Discard, and an escaping exception is a failed
        # call: every model failure is caught and discards the step
        try:
            self.evaluate(step_size)
        except Exception as exc:  # bad input (ValueError) or a model failure
            kind = "" if isinstance(exc, ValueError) else f"internal error {type(exc).__name__}: "
            self.report(f"step at t = {current_time:g} s discarded: {kind}{exc}", Fmi2Status.discard)
            return False
        return True

    # --- FMU state: every variable and the model's state as plain data (JSON), never pickle -----------
    def _get_fmu_state(self):
        return {"format": self.STATE_FORMAT, "values": dict(self.values),
                "model": self.model_data() if self.initialised else None}

    def _set_fmu_state(self, state):
        try:
            self._restore(state)
        except Exception as exc:  # corrupted or foreign: the instance keeps its current state
            self.fail(f"FMU state rejected: {exc}")
        self._refresh_fast()

    def restore_values(self, state: dict) -> dict:
        """The variable values of a state blob, cast and range-checked (a subclass may read more keys)."""
        values = state["values"]
        if not isinstance(values, dict) or set(values) != set(self.values):
            raise ValueError("its variables do not match this FMU")
        restored = {var.name: CAST[var.type](values[var.name]) for var in self.VARIABLES}
        for var in self.VARIABLES:
            if var.causality != "output":
                problem = self.check_value(var, restored[var.name], restored)
                if problem:
                    raise ValueError(problem)
        return restored

    def _restore(self, state) -> None:
        if not isinstance(state, dict) or state.get("format") != self.STATE_FORMAT:
            reason = state.get("rejected") if isinstance(state, dict) and "rejected" in state else \
                f"not an {self.STATE_FORMAT} state"
            raise ValueError(reason)
        restored = self.restore_values(state)
        if (state["model"] is None) == self.initialised:
            raise ValueError("it was taken in another phase (before/after initialisation) than this instance")
        if self.initialised:
            self.restore_model_data(state["model"])
        self.values = restored

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return json.dumps(state).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(data: bytes):
        # WORKAROUND (pythonfmu 0.7.0): called on the class, so a failure here cannot be made safe: bad bytes become
        # a marker that fmi2SetFMUstate rejects with a message
        try:
            return json.loads(data.decode("utf-8"))
        except Exception as exc:
            return {"rejected": f"the serialized state is not valid UTF-8 JSON ({type(exc).__name__})"}
