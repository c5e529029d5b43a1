"""Write modelDescription.xml for FMI 2.0 and FMI 3.0 from the one variable table."""

from __future__ import annotations

from xml.sax.saxutils import quoteattr

from . import dependencies, provenance
from .variable_table import Variable

MODEL_NAME = "SlingshotWeb"
MODEL_IDENTIFIER = "SlingshotWeb"
DESCRIPTION = ("Slingshot spider web: 2-D coupled damped piecewise oscillator "
               "(Challita, Alexander et al.; silk only pulls)")
#: The FMU's log categories (LOG_CATEGORY_NAMES in fmu_src/instance.c, in the same order). With
#: loggingOn = false at instantiation an FMI 3 FMU logs nothing, an FMI 2 FMU only warnings and
#: errors (FMI 2.0.5 section 2.1.3); fmi2/3SetDebugLogging switches each category.
LOG_CATEGORIES = {
    "logEvents": "Informational messages: what the FMU decided (status OK)",
    "logStatusWarning": "Warnings",
    "logStatusDiscard": "Why a doStep was discarded",
    "logStatusError": "Errors: bad input or call sequence",
}
DEFAULT_EXPERIMENT = {"startTime": "0", "stopTime": "0.2", "tolerance": "1e-08",
                      "stepSize": "0.0001"}
#: The states' nominal sizes, as fmi2/3GetNominalsOfContinuousStates return them
#: (STATE_NOMINALS in fmu_src/web_instance.c; tests/test_fmu_conformance.py checks they agree).
STATE_NOMINALS = {"position.x": "0.01", "velocity.x": "1", "position.y": "0.01",
                  "velocity.y": "1", "energy.dissipated": "1e-05"}

# quantity (FMI 3 declared type) of every unit the table uses
QUANTITIES = {
    "1": "Ratio", "s": "Time", "m": "Length", "kg": "Mass", "N": "Force", "N/m": "Stiffness",
    "kg/s": "LinearDamping", "kg/m": "QuadraticDamping", "Pa": "Pressure",
    "Pa.s": "DynamicViscosity", "kg/m3": "Density", "m/s": "Velocity", "m/s2": "Acceleration",
    "J": "Energy", "W": "Power",
}

# SI base-unit exponents of every unit the table uses
UNITS = {
    "1": {}, "s": {"s": 1}, "m": {"m": 1}, "kg": {"kg": 1}, "N": {"kg": 1, "m": 1, "s": -2},
    "N/m": {"kg": 1, "s": -2}, "kg/s": {"kg": 1, "s": -1}, "kg/m": {"kg": 1, "m": -1},
    "Pa": {"kg": 1, "m": -1, "s": -2}, "Pa.s": {"kg": 1, "m": -1, "s": -1},
    "kg/m3": {"kg": 1, "m": -3}, "m/s": {"m": 1, "s": -1}, "m/s2": {"m": 1, "s": -2},
    "J": {"kg": 1, "m": 2, "s": -2}, "W": {"kg": 1, "m": 2, "s": -3},
}

CAUSALITY = {"PARAMETER": "parameter", "CALCULATED": "calculatedParameter", "INPUT": "input",
             "OUTPUT": "output", "LOCAL": "local", "INDEPENDENT": "independent"}
VARIABILITY = {"FIXED": "fixed", "TUNABLE": "tunable", "CONTINUOUS": "continuous",
               "DISCRETE": "discrete"}
INITIAL = {"EXACT": "exact", "CALCULATED": "calculated", "NONE": None}
#: element name of each variable type, by FMI version
TYPE_TAGS = {"2.0": {"REAL": "Real", "INTEGER": "Integer", "BOOLEAN": "Boolean"},
             "3.0": {"REAL": "Float64", "INTEGER": "Int32", "BOOLEAN": "Boolean"}}


def _attrs(pairs: dict) -> str:
    return "".join(f" {k}={quoteattr(str(v))}" for k, v in pairs.items() if v is not None)


def _unit_definitions(variables: list[Variable]) -> list[str]:
    used = sorted({v.unit for v in variables if v.unit})
    unknown = [u for u in used if u not in UNITS]
    if unknown:
        raise ValueError(f"units without a definition in buildtools/model_description.py: {unknown}")
    lines = ["  <UnitDefinitions>"]
    for unit in used:
        lines.append(f"    <Unit name={quoteattr(unit)}><BaseUnit{_attrs(UNITS[unit])}/></Unit>")
    lines.append("  </UnitDefinitions>")
    return lines


def _fmi3_type_definitions(variables: list[Variable]) -> list[str]:
    """One Float64Type per quantity, carrying the unit (FMI 3 declared types), and one per
    state quantity that also carries the states' nominal (fmi-sim's schema, like its unit, has
    no nominal on a Float64 variable itself)."""
    used = sorted({v.unit for v in variables if v.unit and v.type == "REAL"})
    lines = ["  <TypeDefinitions>"]
    lines += [f"    <Float64Type{_attrs({'name': QUANTITIES[u], 'quantity': QUANTITIES[u], 'unit': u})}/>"
              for u in used]
    lines += [f"    <Float64Type{_attrs({'name': _state_type(v), 'quantity': QUANTITIES[v.unit], 'unit': v.unit, 'nominal': STATE_NOMINALS[v.name]})}/>"
              for v in variables if v.name in STATE_NOMINALS]
    lines.append("  </TypeDefinitions>")
    return lines


def _state_type(v: Variable) -> str:
    """The FMI 3 declared type of state `v`: its quantity with its nominal."""
    return f"{QUANTITIES[v.unit]}.{v.name}"


def _log_categories() -> list[str]:
    lines = ["  <LogCategories>"]
    for name, text in LOG_CATEGORIES.items():
        lines.append(f"    <Category{_attrs({'name': name, 'description': text})}/>")
    lines.append("  </LogCategories>")
    return lines


def _start(v: Variable) -> str | None:
    """The start attribute, where the FMI rules require or allow one."""
    if v.causality not in ("PARAMETER", "INPUT"):
        return None
    if v.type == "BOOLEAN":
        return "false" if v.start in ("0", "false") else "true"
    return v.start


def _type_attrs(v: Variable, derivative_index: str | None, declared_types: bool) -> dict:
    """Attributes of the type element; FMI 3 gives units through declared types."""
    attrs: dict = {"start": _start(v)}
    if v.has_range:
        attrs["min"] = v.min
        attrs["max"] = v.max
    if v.type == "REAL" and v.unit:
        if declared_types:
            attrs["declaredType"] = _state_type(v) if v.name in STATE_NOMINALS else QUANTITIES[v.unit]
        else:
            attrs["unit"] = v.unit
    if v.name in STATE_NOMINALS and not declared_types:
        attrs["nominal"] = STATE_NOMINALS[v.name]
    if derivative_index is not None:
        attrs["derivative"] = derivative_index
    return attrs


def _derivatives(variables: list[Variable]) -> list[Variable]:
    return [v for v in variables if v.derivative_of]


def _dependency_list(names, key) -> str:
    """The dependencies attribute: the knowns' indices (FMI 2) or value references (FMI 3),
    in ascending order."""
    return " ".join(str(k) for k in sorted(key[n] for n in names))


def _initial_unknowns(variables: list[Variable]) -> list[Variable]:
    return [v for v in variables
            if v.causality in ("OUTPUT", "CALCULATED") or (v.derivative_of and v.initial != "EXACT")]


def fmi2_variables(variables: list[Variable]) -> list[Variable]:
    """The variables an FMI 2.0 model description declares: all but the independent one.

    The independent variable (time) is left out: FMI 2.0 makes it optional, forbids it a start
    value and an initial attribute, and FMI Library (libcosim's importer) then reports "Start
    attribute is required for this causality, variability and initial combination" for it, as
    its table of default initial values has no entry for an independent variable. FMI 3.0 keeps
    it (there it is required).
    """
    return [v for v in variables if v.causality != "INDEPENDENT"]


def fmi2_model_description(variables: list[Variable], guid: str, sources: list[str],
                           version: str) -> str:
    """modelDescription.xml for FMI 2.0 (Model Exchange and Co-Simulation), without the
    independent variable (`fmi2_variables`)."""
    variables = fmi2_variables(variables)
    index = {v.name: i for i, v in enumerate(variables, start=1)}
    source_files = ["      <SourceFiles>"] + [f"        <File name={quoteattr(s)}/>" for s in sources] + ["      </SourceFiles>"]
    common = {"modelIdentifier": MODEL_IDENTIFIER, "canGetAndSetFMUstate": "true",
              "canSerializeFMUstate": "true", "providesDirectionalDerivative": "true"}
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           "<fmiModelDescription" + _attrs({
               "fmiVersion": "2.0", "modelName": MODEL_NAME, "guid": guid,
               "description": DESCRIPTION, **provenance.attributes(),
               "generationTool": "slingshot-web build_fmu.py",
               "version": version, "variableNamingConvention": "structured",
               "numberOfEventIndicators": 3}) + ">",
           "  <ModelExchange" + _attrs(common) + ">", *source_files, "  </ModelExchange>",
           "  <CoSimulation" + _attrs({**common, "canHandleVariableCommunicationStepSize": "true"})
           + ">", *source_files, "  </CoSimulation>",
           *_unit_definitions(variables), *_log_categories(),
           "  <DefaultExperiment" + _attrs(DEFAULT_EXPERIMENT) + "/>",
           "  <ModelVariables>"]
    for i, v in enumerate(variables, start=1):
        out.append(f"    <!-- {i} -->")
        out.append("    <ScalarVariable" + _attrs({
            "name": v.name, "valueReference": v.vr, "description": v.description,
            "causality": CAUSALITY[v.causality], "variability": VARIABILITY[v.variability],
            "initial": INITIAL[v.initial]}) + ">")
        derivative = str(index[v.derivative_of]) if v.derivative_of else None
        tag = TYPE_TAGS["2.0"][v.type]
        out.append(f"      <{tag}{_attrs(_type_attrs(v, derivative, False))}/>")
        out.append("    </ScalarVariable>")
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f'      <Unknown index="{index[v.name]}" '
            f'dependencies="{_dependency_list(dependencies.continuous(v.name), index)}"/>'
            for v in variables if v.causality == "OUTPUT"]
    out += ["    </Outputs>", "    <Derivatives>"]
    out += [f'      <Unknown index="{index[d.name]}" '
            f'dependencies="{_dependency_list(dependencies.continuous(d.name), index)}"/>'
            for d in _derivatives(variables)]
    out += ["    </Derivatives>", "    <InitialUnknowns>"]
    out += [f'      <Unknown index="{index[v.name]}" '
            f'dependencies="{_dependency_list(dependencies.initial(v.name), index)}"/>'
            for v in _initial_unknowns(variables)]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def fmi3_model_description(variables: list[Variable], token: str, version: str) -> str:
    """modelDescription.xml for FMI 3.0 (Model Exchange and Co-Simulation)."""
    by_name = {v.name: v for v in variables}
    common = {"modelIdentifier": MODEL_IDENTIFIER, "canGetAndSetFMUState": "true",
              "canSerializeFMUState": "true", "providesDirectionalDerivatives": "true"}
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           "<fmiModelDescription" + _attrs({
               "fmiVersion": "3.0", "modelName": MODEL_NAME, "instantiationToken": token,
               "description": DESCRIPTION, **provenance.attributes(),
               "generationTool": "slingshot-web build_fmu.py",
               "version": version, "variableNamingConvention": "structured"}) + ">",
           "  <ModelExchange" + _attrs({**common, "needsCompletedIntegratorStep": "false"}) + "/>",
           "  <CoSimulation" + _attrs({**common, "canHandleVariableCommunicationStepSize": "true",
                                        "hasEventMode": "false"}) + "/>",
           *_unit_definitions(variables), *_fmi3_type_definitions(variables), *_log_categories(),
           "  <DefaultExperiment" + _attrs(DEFAULT_EXPERIMENT) + "/>",
           "  <ModelVariables>"]
    for v in variables:
        tag = TYPE_TAGS["3.0"][v.type]
        derivative = str(by_name[v.derivative_of].vr) if v.derivative_of else None
        attrs = {"name": v.name, "valueReference": v.vr, "description": v.description,
                 "causality": CAUSALITY[v.causality], "variability": VARIABILITY[v.variability],
                 "initial": INITIAL[v.initial], **_type_attrs(v, derivative, True)}
        out.append(f"    <{tag}{_attrs(attrs)}/>")
    out += ["  </ModelVariables>", "  <ModelStructure>"]
    vrs = {v.name: v.vr for v in variables}
    out += [f'    <Output valueReference="{v.vr}" '
            f'dependencies="{_dependency_list(dependencies.continuous(v.name), vrs)}"/>'
            for v in variables if v.causality == "OUTPUT"]
    out += [f'    <ContinuousStateDerivative valueReference="{d.vr}" '
            f'dependencies="{_dependency_list(dependencies.continuous(d.name), vrs)}"/>'
            for d in _derivatives(variables)]
    out += [f'    <InitialUnknown valueReference="{v.vr}" '
            f'dependencies="{_dependency_list(dependencies.initial(v.name), vrs)}"/>'
            for v in _initial_unknowns(variables)]
    out += [f'    <EventIndicator valueReference="{v.vr}"/>'
            for v in variables if v.name.startswith("stretch.")]
    out += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def fmi3_build_description(sources: list[str], model_identifier: str = MODEL_IDENTIFIER) -> str:
    """sources/buildDescription.xml for FMI 3.0 importers that compile the source FMU."""
    files = "\n".join(f"      <SourceFile name={quoteattr(s)}/>" for s in sources)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n'
            '<fmiBuildDescription fmiVersion="3.0">\n'
            f'  <BuildConfiguration modelIdentifier="{model_identifier}">\n'
            '    <SourceFileSet language="C99">\n'
            f"{files}\n"
            "    </SourceFileSet>\n"
            "  </BuildConfiguration>\n"
            "</fmiBuildDescription>\n")
