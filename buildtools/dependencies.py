"""The declared dependencies of the web FMU's ModelStructure (FMI 2.0 section 3.2.2, FMI 3.0
section 2.4.8): which knowns each output, state derivative and initial unknown depends on
directly, so that a master can tell an algebraic loop from a false one.

Continuous time (after initialisation) the knowns are the states and the inputs; in
Initialization Mode they are the parameters and the inputs (the states follow from
``release.x0`` and ``release.y0``, at rest). ``tests/test_fmu_conformance.py`` checks both
tables against the FMU's directional derivatives: every undeclared partial is exactly zero and
every declared continuous-time one is non-zero somewhere along a launch.
"""

from __future__ import annotations

POSITIONS = ("position.x", "position.y")
VELOCITIES = ("velocity.x", "velocity.y")
STATES = (*POSITIONS, *VELOCITIES)
LENGTH_CHANGE = "input.tensionRestLengthChange"

#: Direct dependencies of each output on states and inputs. Positions and velocities are states
#: (no input acts on them directly); the accelerations and the tension force depend on inputs.
OUTPUTS = {
    "position.x": ("position.x",), "velocity.x": ("velocity.x",),
    "position.y": ("position.y",), "velocity.y": ("velocity.y",),
    "energy.dissipated": ("energy.dissipated",),
    "acceleration.x": (*STATES, "input.force.x", LENGTH_CHANGE),
    "acceleration.y": (*STATES, "input.force.y", LENGTH_CHANGE),
    "force.radial1.x": POSITIONS, "force.radial1.y": POSITIONS,
    "force.radial2.x": POSITIONS, "force.radial2.y": POSITIONS,
    "force.tension.x": (*POSITIONS, LENGTH_CHANGE), "force.tension.y": (*POSITIONS, LENGTH_CHANGE),
    "force.webDrag.x": (*POSITIONS, "velocity.x"), "force.webDrag.y": (*POSITIONS, "velocity.y"),
    "force.spiderDrag.x": STATES, "force.spiderDrag.y": STATES,
    "stretch.radial1": POSITIONS, "stretch.radial2": POSITIONS,
    "stretch.tension": (*POSITIONS, LENGTH_CHANGE),
    "taut.radial1": POSITIONS, "taut.radial2": POSITIONS,
    "taut.tension": (*POSITIONS, LENGTH_CHANGE),
    "energy.kinetic": VELOCITIES,
    "energy.elastic": (*POSITIONS, LENGTH_CHANGE),
    "power.dissipation": STATES,
}

#: Each state derivative is the output that equals it.
DERIVATIVES = {"der(position.x)": "velocity.x", "der(velocity.x)": "acceleration.x",
               "der(position.y)": "velocity.y", "der(velocity.y)": "acceleration.y",
               "der(energy.dissipated)": "power.dissipation"}

RADIAL = ("radial.count", "radial.E", "radial.diameter", "radial.restLength",
          "radial.stiffnessScale")
#: What shapes each radial beyond Kr: the stiffness asymmetry and the radial's own rest length.
RADIAL1 = (*RADIAL, "radial.stiffnessAsymmetry", "radial1.restLengthChange")
RADIAL2 = (*RADIAL, "radial.stiffnessAsymmetry", "radial2.restLengthChange")
TENSION = ("tension.E", "tension.diameter", "tension.restLength", "tension.stiffnessScale")
WEB_DRAG = ("radial.count", "radial.length", "capture.segmentsPerRadial",
            "capture.segmentLength", "air.viscosity", "web.dragScale")
SPIDER_DRAG = ("spider.diameter", "spider.dragCoefficient", "air.density")
RELEASE = ("release.x0", "release.y0")
DIRECTION = "formulation.trueTensionDirection"
ACCELERATION = (*RELEASE, *RADIAL1, "radial2.restLengthChange", *TENSION, DIRECTION,
                "spider.mass", "release.time", LENGTH_CHANGE)

#: Direct dependencies of each initial unknown on parameters and inputs. At release the spider
#: is at rest, so the drags, the kinetic energy and the dissipation are 0 whatever the
#: parameters; release.time decides whether the spider is still held (no acceleration).
INITIAL = {
    "radial.stiffness": RADIAL[1:] + ("radial.count",), "tension.stiffness": TENSION,
    "web.dragCoefficient": WEB_DRAG, "spider.quadraticDragCoefficient": SPIDER_DRAG,
    "position.x": ("release.x0",), "velocity.x": (), "position.y": ("release.y0",),
    "velocity.y": (), "energy.dissipated": (),
    "acceleration.x": (*ACCELERATION, "radial.xFactor", "input.force.x"),
    "acceleration.y": (*ACCELERATION, "input.force.y"),
    "force.radial1.x": (*RELEASE, *RADIAL1, "radial.xFactor"),
    "force.radial1.y": (*RELEASE, *RADIAL1),
    "force.radial2.x": (*RELEASE, *RADIAL2, "radial.xFactor"),
    "force.radial2.y": (*RELEASE, *RADIAL2),
    "force.tension.x": (*RELEASE, *TENSION, DIRECTION, LENGTH_CHANGE),
    "force.tension.y": (*RELEASE, *TENSION, DIRECTION, LENGTH_CHANGE),
    "force.webDrag.x": (), "force.webDrag.y": (), "force.spiderDrag.x": (),
    "force.spiderDrag.y": (),
    "stretch.radial1": (*RELEASE, "radial.restLength", "radial1.restLengthChange"),
    "stretch.radial2": (*RELEASE, "radial.restLength", "radial2.restLengthChange"),
    "stretch.tension": (*RELEASE, "tension.restLength", LENGTH_CHANGE),
    "taut.radial1": (*RELEASE, "radial.restLength", "radial1.restLengthChange"),
    "taut.radial2": (*RELEASE, "radial.restLength", "radial2.restLengthChange"),
    "taut.tension": (*RELEASE, "tension.restLength", LENGTH_CHANGE),
    "energy.kinetic": (), "energy.elastic": (*RELEASE, *RADIAL1, "radial2.restLengthChange",
                                             *TENSION, LENGTH_CHANGE),
    "power.dissipation": (),
}


def continuous(name: str) -> tuple[str, ...]:
    """Direct dependencies of output or state derivative `name` on states and inputs."""
    return OUTPUTS[DERIVATIVES.get(name, name)]


def initial(name: str) -> tuple[str, ...]:
    """Direct dependencies of initial unknown `name` on parameters and inputs."""
    return INITIAL[DERIVATIVES.get(name, name)]
