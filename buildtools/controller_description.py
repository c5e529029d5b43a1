"""modelDescription.xml of the controller FMU (Co-Simulation only, FMI 2.0 and 3.0).

The controller is a sampled PID (``fmu_src/controller/``): no continuous states, no event
indicators, no directional derivatives. Its outputs change only in ``doStep``, so they have no
direct dependency on the inputs (``dependencies=""``). A step may be of any size (the samples
inside it are taken), so ``canHandleVariableCommunicationStepSize`` is true. The shared pieces
(units, declared types, log categories, variable attributes, authorship and license, the FMI 2
variable set) come from :mod:`buildtools.model_description` and :mod:`buildtools.provenance`.
"""

from __future__ import annotations

from . import provenance
from .model_description import (CAUSALITY, INITIAL, TYPE_TAGS, VARIABILITY, _attrs,
                                _fmi3_type_definitions, _log_categories, _type_attrs,
                                _unit_definitions, fmi2_variables)
from .variable_table import Variable

MODEL_NAME = "SlingshotController"
MODEL_IDENTIFIER = "SlingshotController"
DESCRIPTION = ("Discrete PID controller (filtered derivative on the measurement, travel and rate "
               "limits, anti-windup) for the spider's tension line")
DEFAULT_EXPERIMENT = {"startTime": "0", "stopTime": "0.2", "stepSize": "0.0005"}
_CAPABILITIES = {"canHandleVariableCommunicationStepSize": "true"}


def _root(version: str, guid_attribute: str, guid: str, release: str) -> str:
    return "<fmiModelDescription" + _attrs({
        "fmiVersion": version, "modelName": MODEL_NAME, guid_attribute: guid,
        "description": DESCRIPTION, **provenance.attributes(),
        "generationTool": "slingshot-web build_fmu.py",
        "version": release, "variableNamingConvention": "structured"}) + ">"


def fmi2_controller_description(variables: list[Variable], guid: str, sources: list[str],
                                release: str) -> str:
    """modelDescription.xml for FMI 2.0 Co-Simulation, without the independent variable
    (:func:`buildtools.model_description.fmi2_variables`)."""
    variables = fmi2_variables(variables)
    index = {v.name: i for i, v in enumerate(variables, start=1)}
    outputs = [v for v in variables if v.causality == "OUTPUT"]
    out = ['<?xml version="1.0" encoding="UTF-8"?>', _root("2.0", "guid", guid, release),
           "  <CoSimulation" + _attrs({"modelIdentifier": MODEL_IDENTIFIER,
                                        "canGetAndSetFMUstate": "true",
                                        "canSerializeFMUstate": "true", **_CAPABILITIES}) + ">",
           "      <SourceFiles>", *[f"        <File{_attrs({'name': s})}/>" for s in sources],
           "      </SourceFiles>", "  </CoSimulation>",
           *_unit_definitions(variables), *_log_categories(),
           "  <DefaultExperiment" + _attrs(DEFAULT_EXPERIMENT) + "/>", "  <ModelVariables>"]
    for v in variables:
        out.append("    <ScalarVariable" + _attrs({
            "name": v.name, "valueReference": v.vr, "description": v.description,
            "causality": CAUSALITY[v.causality], "variability": VARIABILITY[v.variability],
            "initial": INITIAL[v.initial]}) + ">")
        out.append(f"      <{TYPE_TAGS['2.0'][v.type]}{_attrs(_type_attrs(v, None, False))}/>")
        out.append("    </ScalarVariable>")
    out += ["  </ModelVariables>", "  <ModelStructure>", "    <Outputs>"]
    out += [f'      <Unknown index="{index[v.name]}" dependencies=""/>' for v in outputs]
    out += ["    </Outputs>", "    <InitialUnknowns>"]
    out += [f'      <Unknown index="{index[v.name]}" dependencies=""/>' for v in outputs]
    out += ["    </InitialUnknowns>", "  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)


def fmi3_controller_description(variables: list[Variable], token: str, release: str) -> str:
    """modelDescription.xml for FMI 3.0 Co-Simulation."""
    outputs = [v for v in variables if v.causality == "OUTPUT"]
    out = ['<?xml version="1.0" encoding="UTF-8"?>', _root("3.0", "instantiationToken", token, release),
           "  <CoSimulation" + _attrs({"modelIdentifier": MODEL_IDENTIFIER,
                                        "canGetAndSetFMUState": "true",
                                        "canSerializeFMUState": "true", **_CAPABILITIES,
                                        "hasEventMode": "false"}) + "/>",
           *_unit_definitions(variables), *_fmi3_type_definitions(variables), *_log_categories(),
           "  <DefaultExperiment" + _attrs(DEFAULT_EXPERIMENT) + "/>", "  <ModelVariables>"]
    for v in variables:
        attrs = {"name": v.name, "valueReference": v.vr, "description": v.description,
                 "causality": CAUSALITY[v.causality], "variability": VARIABILITY[v.variability],
                 "initial": INITIAL[v.initial], **_type_attrs(v, None, True)}
        out.append(f"    <{TYPE_TAGS['3.0'][v.type]}{_attrs(attrs)}/>")
    out += ["  </ModelVariables>", "  <ModelStructure>"]
    out += [f'    <Output valueReference="{v.vr}" dependencies=""/>' for v in outputs]
    out += [f'    <InitialUnknown valueReference="{v.vr}" dependencies=""/>' for v in outputs]
    out += ["  </ModelStructure>", "</fmiModelDescription>", ""]
    return "\n".join(out)
