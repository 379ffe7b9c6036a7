"""FMI 2.0 co-simulation FMU of the controller: ``<prefix>.fmu``.

The FMU runs the float C export (:mod:`surrogate.export.cfloat`): its
lookups ``<prefix>_cav``, ``<prefix>_tau`` and ``<prefix>_policy`` of the
inputs ``vc_m_s`` and ``ho_m`` and, when the table carries a flight law
(``table.meta["flight"]``), the law ``<prefix>_flight_step`` stepped in
``fmi2DoStep`` once per control period from six sensor inputs. The archive
holds ``modelDescription.xml`` (units and descriptions), the C sources under
``sources/`` (the table, and the FMI interface :mod:`surrogate.export.fmi2_glue`)
and the library compiled for this host with the system C compiler
(``$CC``, else ``cc``, else ``gcc``) under ``binaries/<platform>/<prefix>.so``
(``.dylib`` on macOS). The model identifier is the symbol prefix; the GUID
is a hash of the sources, so the same table gives the same GUID.
"""

from __future__ import annotations

import hashlib
import io
import subprocess
import sys
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from surrogate import __version__
from surrogate._compiler import find_compiler
from surrogate.control.flight_meta import flight_law_of
from surrogate.crossing_table import provenance
from surrogate.errors import InputError
from surrogate.export.cfloat import c_sources
from surrogate.export.fmi2_glue import glue_source, variables

__all__ = ["BUILD_FLAGS", "files", "find_compiler", "fmu_bytes", "host_platform"]

#: Flags the FMU's library is compiled with: no fused multiply-add, so the
#: flight law is the bit-exact twin of :class:`~surrogate.control.flight.FlightLaw`.
BUILD_FLAGS = ("-std=c99", "-O2", "-ffp-contract=off", "-fPIC", "-shared", "-fvisibility=hidden")

#: FMI unit name -> (SI base-unit exponents, factor).
_UNITS = {
    "m/s": ({"m": 1, "s": -1}, 1.0),
    "m": ({"m": 1}, 1.0),
    "N.s/mm": ({"kg": 1, "s": -1}, 1000.0),
    "N.m": ({"kg": 1, "m": 2, "s": -2}, 1.0),
    "rad": ({"rad": 1}, 1.0),
    "rad/s": ({"rad": 1, "s": -1}, 1.0),
    "m/s2": ({"m": 1, "s": -2}, 1.0),
}


def host_platform() -> tuple[str, str]:
    """The FMI platform folder and library suffix of this host, e.g. ``("linux64", ".so")``.

    Raises
    ------
    InputError
        A host the FMU cannot be built on (not a 64-bit Linux or macOS).
    """
    if sys.maxsize > 2**32 and sys.platform.startswith("linux"):
        return "linux64", ".so"
    if sys.maxsize > 2**32 and sys.platform == "darwin":
        return "darwin64", ".dylib"
    raise InputError(f"the fmu export compiles the controller for this host and supports 64-bit "
                     f"Linux and macOS, got {sys.platform!r}; build it on one of those")


def _build(sources: dict[str, str], prefix: str, suffix: str) -> bytes:
    cc = find_compiler()
    if cc is None:
        raise InputError("the fmu export needs a C compiler ($CC, cc or gcc on the PATH), found "
                         "none; install one or set CC")
    with tempfile.TemporaryDirectory() as d:
        for name, text in sources.items():
            (Path(d) / name).write_text(text)
        lib = Path(d) / f"{prefix}{suffix}"
        cmd = [cc, *BUILD_FLAGS, "-o", str(lib), *(n for n in sources if n.endswith(".c"))]
        r = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
        if r.returncode != 0:
            first = (r.stderr.strip().splitlines() or ["no message"])[0]
            raise InputError(f"the fmu export's C did not compile with {cc} (exit "
                             f"{r.returncode}: {first}); check the compiler or set CC")
        return lib.read_bytes()


def _unit_definitions(used) -> str:
    rows = []
    for name in sorted(set(used) - {""}):
        base, factor = _UNITS[name]
        attrs = " ".join(f'{k}="{v}"' for k, v in base.items())
        attrs += f' factor="{factor!r}"' if factor != 1.0 else ""
        rows.append(f'    <Unit name="{name}">\n      <BaseUnit {attrs}/>\n    </Unit>')
    return "  <UnitDefinitions>\n" + "\n".join(rows) + "\n  </UnitDefinitions>\n"


def _scalar(vr: int, v) -> str:
    unit = f" unit={quoteattr(v.unit)}" if v.unit else ""
    if v.causality == "input":
        head, elem = 'variability="continuous"', f'<Real start="0.0"{unit}/>'
    elif v.type == "Real" and v.name.startswith("flight_"):
        head, elem = 'variability="discrete" initial="exact"', f'<Real start="0.0"{unit}/>'
    elif v.type == "Boolean":
        head, elem = 'variability="discrete" initial="exact"', '<Boolean start="false"/>'
    elif v.type == "Integer":
        head, elem = 'variability="discrete" initial="calculated"', "<Integer/>"
    else:
        head, elem = 'variability="continuous" initial="calculated"', f"<Real{unit}/>"
    return (f'    <ScalarVariable name="{v.name}" valueReference="{vr}" causality='
            f'"{v.causality}" {head}\n      description={quoteattr(v.description)}>\n'
            f"      {elem}\n    </ScalarVariable>")


def _structure(vs) -> str:
    outs, init = [], []
    for i, v in enumerate(vs, start=1):
        if v.causality != "output":
            continue
        if v.name.startswith("flight_"):  # set in fmi2DoStep: no direct feed-through
            outs.append(f'      <Unknown index="{i}" dependencies=""/>')
        else:
            row = f'      <Unknown index="{i}" dependencies="1 2" dependenciesKind=' \
                  '"dependent dependent"/>'
            outs.append(row)
            init.append(row.replace(' dependenciesKind="dependent dependent"', ""))
    return ("  <ModelStructure>\n    <Outputs>\n" + "\n".join(outs) + "\n    </Outputs>\n"
            "    <InitialUnknowns>\n" + "\n".join(init) + "\n    </InitialUnknowns>\n"
            "  </ModelStructure>\n")


def model_description(table, prefix: str, guid: str, period_s: float | None) -> str:
    """The text of ``modelDescription.xml``."""
    vs = variables(period_s is not None)
    prov = provenance(table)
    law = (f"; with the flight law stepped once every {period_s:g} s" if period_s else "")
    desc = (f"Crossing controller: optimal c_AV, wheel torque and torque policy over vehicle "
            f"speed and obstacle height{law} (table sha256 {prov['table_sha256']})")
    experiment = (f'  <DefaultExperiment startTime="0.0" stepSize="{period_s!r}"/>\n'
                  if period_s else "")
    return (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="2.0" '
            f'modelName="{prefix}" guid="{{{guid}}}"\n  description={quoteattr(desc)}\n'
            f'  generationTool="surrogate {__version__}" variableNamingConvention="flat" '
            f'numberOfEventIndicators="0">\n'
            f'  <CoSimulation modelIdentifier="{prefix}" '
            f'canHandleVariableCommunicationStepSize="true"\n'
            '    canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="false"\n'
            '    canSerializeFMUstate="false" providesDirectionalDerivative="false">\n'
            f'    <SourceFiles>\n      <File name="{prefix}_table.c"/>\n'
            f'      <File name="{prefix}_fmi2.c"/>\n    </SourceFiles>\n  </CoSimulation>\n'
            + _unit_definitions(v.unit for v in vs) + experiment + "  <ModelVariables>\n"
            + "\n".join(_scalar(i, v) for i, v in enumerate(vs, start=1))
            + "\n  </ModelVariables>\n" + _structure(vs) + "</fmiModelDescription>\n")


def fmu_bytes(table, prefix: str = "crossing") -> bytes:
    """The FMU archive of ``table`` (compiled for this host).

    Raises
    ------
    InputError
        The table or prefix cannot be exported to C, the host is not supported, or there
        is no working C compiler.
    """
    h, c = c_sources(table, prefix)
    law = flight_law_of(table)
    period_s = None if law is None else float(law.params.control_period_s)
    digest = hashlib.sha256("\0".join((__version__, prefix, h, c, repr(period_s),
                                       repr(variables(law is not None)))).encode()).digest()
    guid = str(uuid.UUID(bytes=digest[:16]))
    sources = {f"{prefix}_table.h": h, f"{prefix}_table.c": c,
               f"{prefix}_fmi2.c": glue_source(prefix, "{" + guid + "}", period_s)}
    platform, suffix = host_platform()
    lib = _build(sources, prefix, suffix)
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as z:
        def put(name, data, mode=0o644):
            info = zipfile.ZipInfo(name, date_time=(1980, 1, 1, 0, 0, 0))
            info.external_attr = mode << 16
            z.writestr(info, data, compress_type=zipfile.ZIP_DEFLATED)

        put("modelDescription.xml", model_description(table, prefix, guid, period_s))
        for name, text in sources.items():
            put(f"sources/{name}", text)
        put(f"binaries/{platform}/{prefix}{suffix}", lib, 0o755)
    return buf.getvalue()


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, bytes]:
    """File name -> content of the ``fmu`` format: ``<prefix>.fmu``."""
    return {f"{prefix}.fmu": fmu_bytes(table, prefix)}
