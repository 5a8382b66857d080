"""fmpy hosts that drive only the built tire FMU (dist/OffroadTire.fmu), the way a user's own script would.

They never import the physics package: everything they know about the tire comes through the FMU interface of
docs/fmu.md. Commands (run from the repository root):

    python -m example_hosts.straight_braking   straight-line braking on soft soil (seed 001 section 3.5)
    python -m example_hosts.curve_braking      braking on a 10 m radius circle with a path controller
    python -m example_hosts.sweep              braking distance vs brake torque (seed 001 Fig. 8)
    python -m example_hosts.rig                single-wheel test rig, load mode, slip sweeps
    python -m example_hosts.regression         short manoeuvres against the references kept in the repo

docs/hosts.md describes the vehicle model, the manoeuvres and the regression tolerances.
"""
