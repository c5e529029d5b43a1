"""A system of FMUs as an SSP 1.0 file: write it, read it back, check it.

An ``.ssp`` is a zip holding ``SystemStructure.ssd`` (the components and their connections),
one ``.ssv`` parameter set per component and the FMUs, all under ``resources/`` (System
Structure and Parameterization 1.0). :func:`write_ssp` writes one; :func:`read_ssp` unpacks it
and checks what a master needs: every referenced FMU is in the archive, every connector,
connection and parameter names a variable of its FMU with the right causality.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Sequence
from xml.etree import ElementTree as ET
from xml.sax.saxutils import quoteattr

from .archives import extract
from .errors import SlingctlError
from .fileio import atomic_path
from .modeldesc import VariableInfo, variables
from .ownership import MARK

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
SSD_NAME = "SystemStructure.ssd"
FMU_TYPE = "application/x-fmu-sharedlibrary"
_TAGS = {"Real": "Real", "Integer": "Integer", "Boolean": "Boolean"}


@dataclass(frozen=True)
class Component:
    """One FMU of the system.

    Attributes
    ----------
    name : str
        Instance name in the system (letters, digits, underscores).
    fmu : pathlib.Path
        The FMU file (when writing: where to copy it from; when read: where it was unpacked).
    parameters : dict
        Start values by variable name (written to the component's ``.ssv``).
    """

    name: str
    fmu: Path
    parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """An output of one component feeding an input of another."""

    start_element: str
    start_connector: str
    end_element: str
    end_connector: str


@dataclass(frozen=True)
class System:
    """Components, connections and the default experiment of an SSP."""

    name: str
    components: tuple
    connections: tuple
    start_time: float = 0.0
    stop_time: float = 0.2

    def component(self, name: str) -> Component:
        """The component called `name`."""
        for c in self.components:
            if c.name == name:
                return c
        raise SlingctlError(f"the system has no component '{name}' (it has "
                            f"{', '.join(c.name for c in self.components)})")


# ---- checks ------------------------------------------------------------------------------------


def _variable(component: Component, name: str, causalities: Sequence[str],
              role: str) -> VariableInfo:
    known = variables(component.fmu)
    if name not in known:
        raise SlingctlError(f"{role} '{name}' is not a variable of component "
                            f"'{component.name}' ({component.fmu.name})")
    info = known[name]
    if info.causality not in causalities:
        raise SlingctlError(f"{role} '{component.name}.{name}' is a {info.causality}, "
                            f"not a {' or '.join(causalities)}")
    return info


def check_system(system: System) -> None:
    """Raise SlingctlError naming the first problem: a missing FMU, a duplicate component, an
    unknown or wrongly directed connector, a parameter that is not one.

    Parameters
    ----------
    system : System
        The components, their parameter values and connections.
    """
    names = [c.name for c in system.components]
    if len(set(names)) != len(names):
        raise SlingctlError(f"component names must be unique: {names}")
    for c in system.components:
        if not c.fmu.is_file():
            raise SlingctlError(f"component '{c.name}' references {c.fmu.name}, which does "
                                "not exist")
        for name in c.parameters:
            _variable(c, name, ("parameter", "input"), "parameter")
    for k in system.connections:
        _variable(system.component(k.start_element), k.start_connector, ("output",),
                  "connection start")
        _variable(system.component(k.end_element), k.end_connector, ("input",),
                  "connection end")


# ---- writing -----------------------------------------------------------------------------------


def _value_element(info: VariableInfo, value) -> str:
    if info.type == "Boolean":
        text = "true" if value else "false"
    elif info.type == "Integer":
        text = str(int(value))
    else:
        text = repr(float(value))
    return f"<ssv:{_TAGS[info.type]} value={quoteattr(text)}/>"


def _ssv(component: Component) -> str:
    known = variables(component.fmu)
    rows = [f'    <ssv:Parameter name={quoteattr(n)}>{_value_element(known[n], v)}</ssv:Parameter>'
            for n, v in component.parameters.items()]
    return "\n".join(['<?xml version="1.0" encoding="UTF-8"?>',
                      f'<ssv:ParameterSet xmlns:ssv="{SSV}" version="1.0" '
                      f'name={quoteattr(component.name)}>', "  <ssv:Parameters>", *rows,
                      "  </ssv:Parameters>", "</ssv:ParameterSet>", ""])


def _connectors(system: System, component: Component) -> list[str]:
    used = [(k.start_connector, "output") for k in system.connections
            if k.start_element == component.name]
    used += [(k.end_connector, "input") for k in system.connections
             if k.end_element == component.name]
    known = variables(component.fmu)
    return [f'        <ssd:Connector name={quoteattr(n)} kind="{kind}">'
            f"<ssc:{_TAGS[known[n].type]}/></ssd:Connector>" for n, kind in dict(used).items()]


def _ssd(system: System) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           f'<ssd:SystemStructureDescription xmlns:ssd="{SSD}" xmlns:ssc="{SSC}" '
           f'version="1.0" name={quoteattr(system.name)}>',
           f"  <ssd:System name={quoteattr(system.name)}>", "    <ssd:Elements>"]
    for c in system.components:
        out += [f'      <ssd:Component name={quoteattr(c.name)} '
                f'source="resources/{c.fmu.name}" type="{FMU_TYPE}">',
                "        <ssd:Connectors>", *["  " + line for line in _connectors(system, c)],
                "        </ssd:Connectors>"]
        if c.parameters:
            out += ["        <ssd:ParameterBindings>",
                    f'          <ssd:ParameterBinding source="resources/{c.name}.ssv"/>',
                    "        </ssd:ParameterBindings>"]
        out.append("      </ssd:Component>")
    out += ["    </ssd:Elements>", "    <ssd:Connections>"]
    out += [f"      <ssd:Connection startElement={quoteattr(k.start_element)} "
            f"startConnector={quoteattr(k.start_connector)} endElement={quoteattr(k.end_element)} "
            f"endConnector={quoteattr(k.end_connector)}/>" for k in system.connections]
    out += ["    </ssd:Connections>", "  </ssd:System>",
            f'  <ssd:DefaultExperiment startTime="{system.start_time!r}" '
            f'stopTime="{system.stop_time!r}"/>', "</ssd:SystemStructureDescription>", ""]
    return "\n".join(out)


def write_ssp(path: str | Path, system: System) -> Path:
    """Check `system` and write it as an SSP 1.0 archive at `path` (atomically).

    The FMUs are copied into ``resources/``; two components may share one FMU file.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` file to write.
    system : System
        The system (checked by :func:`check_system`).

    Returns
    -------
    pathlib.Path
        The file written.
    """
    check_system(system)
    with atomic_path(path) as tmp:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as archive:
            archive.comment = MARK.encode()  # slingctl wrote it (slingctl.ownership)
            archive.writestr(SSD_NAME, _ssd(system))
            for fmu in dict.fromkeys(c.fmu for c in system.components):
                archive.write(fmu, f"resources/{fmu.name}")
            for c in system.components:
                if c.parameters:
                    archive.writestr(f"resources/{c.name}.ssv", _ssv(c))
    return Path(path)


# ---- reading -----------------------------------------------------------------------------------


def _parse(path: Path, what: str) -> ET.Element:
    try:
        return ET.parse(path).getroot()
    except (ET.ParseError, OSError) as exc:
        raise SlingctlError(f"{what} {path.name} cannot be read: {exc}") from None


def _inside(folder: Path, reference: str | None, what: str) -> Path:
    if not reference:
        raise SlingctlError(f"{what} has no source attribute")
    relative = PurePosixPath(reference)
    if relative.is_absolute() or ".." in relative.parts:
        raise SlingctlError(f"{what} '{reference}' must be a path inside the SSP")
    return folder.joinpath(*relative.parts)


def _parameters(folder: Path, element: ET.Element, name: str) -> dict:
    values: dict = {}
    for binding in element.iter(f"{{{SSD}}}ParameterBinding"):
        ssv = _inside(folder, binding.get("source"), f"component '{name}' parameter binding")
        if not ssv.is_file():
            raise SlingctlError(f"component '{name}' binds parameters from "
                                f"{binding.get('source')}, which the SSP does not contain")
        for parameter in _parse(ssv, "parameter set").iter(f"{{{SSV}}}Parameter"):
            for value in parameter:
                values[parameter.get("name")] = _value(value, parameter.get("name"), name)
    return values


def _value(element: ET.Element, parameter: str, component: str):
    """The value of one ssv:Parameter's value element (Real, Integer or Boolean)."""
    tag = element.tag.split("}")[-1]
    what = f"component '{component}' parameter {parameter}"
    text = element.get("value", "").strip()
    if tag == "Boolean":
        if text not in _BOOLEANS:
            raise SlingctlError(f"{what}: {text!r} is not a Boolean value (true or false): fix "
                                "it in the SSP's parameter set")
        return _BOOLEANS[text]
    return _number(text, int if tag == "Integer" else float, what)


_BOOLEANS = {"true": True, "1": True, "false": False, "0": False}


def _number(text: str, kind, what: str):
    """`text` as an int or float, refused in one line if it is none (only ASCII is read:
    ``"²".isdigit()`` holds, but ``int("²")`` fails)."""
    try:
        if not text.isascii():
            raise ValueError(text)
        return kind(text)
    except ValueError:
        raise SlingctlError(f"{what}: {text!r} is not a valid {kind.__name__} value: fix it "
                            "in the SSP") from None


def read_ssp(path: str | Path, folder: str | Path) -> System:
    """Unpack the SSP at `path` into `folder` and return its checked system.

    Parameters
    ----------
    path : path-like
        The ``.ssp`` archive.
    folder : path-like
        Where to unpack it (its FMUs are used from there).

    Returns
    -------
    System

    Raises
    ------
    SlingctlError
        The file is not an SSP, references an FMU or parameter set it does not contain, or
        names a variable its FMU does not have.
    """
    path, folder = Path(path), Path(folder)
    if not path.is_file():
        raise SlingctlError(f"SSP file not found: {path}")
    if not zipfile.is_zipfile(path):
        raise SlingctlError(f"{path} is not an SSP (not a zip archive)")
    extract(path, folder, "SSP")
    if not (folder / SSD_NAME).is_file():
        raise SlingctlError(f"{path} holds no {SSD_NAME}")
    root = _parse(folder / SSD_NAME, "system structure")
    system = root.find(f"{{{SSD}}}System")
    if system is None:
        raise SlingctlError(f"{path}: {SSD_NAME} has no ssd:System (SSP 1.0 namespace {SSD})")
    components = []
    for element in system.iter(f"{{{SSD}}}Component"):
        name = element.get("name", "")
        fmu = _inside(folder, element.get("source"), f"component '{name}'")
        if not fmu.is_file():
            raise SlingctlError(f"component '{name}' references {element.get('source')}, "
                                "which the SSP does not contain")
        components.append(Component(name, fmu, _parameters(folder, element, name)))
    connections = tuple(Connection(k.get("startElement"), k.get("startConnector"),
                                   k.get("endElement"), k.get("endConnector"))
                        for k in system.iter(f"{{{SSD}}}Connection"))
    experiment = root.find(f"{{{SSD}}}DefaultExperiment")
    times = {} if experiment is None else experiment.attrib
    start, stop = (_number(times.get(key, default).strip(), float, f"DefaultExperiment {key}")
                   for key, default in (("startTime", "0"), ("stopTime", "0.2")))
    result = System(system.get("name", path.stem), tuple(components), connections, start, stop)
    check_system(result)
    return result

