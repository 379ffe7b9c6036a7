"""ASAP2 (ASAM MCD-2 MC 1.7) description of the exported C tables, for CANape and INCA.

One ``CHARACTERISTIC`` ``MAP`` per C array, with the C symbol as its name
and ``SYMBOL_LINK``, on common axes (``AXIS_PTS``) that are the C
breakpoint arrays: X is the speed vc, Y the obstacle height hO, and the
values are stored as the C arrays ``z[i_vc][j_ho]`` (``COLUMN_DIR``: all Y
of one X, then the next X). Both variants are described:

- ``<prefix>_table.c``: ``<prefix>_cav_table`` and ``<prefix>_tau_table``
  (FLOAT32, identity conversion), their int16 copies ``<prefix>_cav_q16``
  and ``<prefix>_tau_q16`` (SWORD, linear ``OFFSET + SCALE q``), the
  feasibility map ``<prefix>_feasible`` and the policy map
  ``<prefix>_policy_table`` (UBYTE, verbal tables);
- ``<prefix>_table_int.c``: ``<prefix>_int_cav``, ``<prefix>_int_tau`` and
  ``<prefix>_int_policy`` on the Q-format axes ``<prefix>_int_vc_bp`` and
  ``<prefix>_int_ho_bp`` (SLONG, ``phys = q / 2**F``).

Addresses are 0 unless given (:func:`elf_addresses` reads them from a
linked ELF); the ``SYMBOL_LINK`` of every object lets a tool such as
a2ltool fill them in later. Given addresses are checked first
(``check_addresses``): each symbol must be a data object of exactly the
size of this table's array, end below ``2**32`` (an A2L address is 32-bit),
and a generated source file is described whole or not at all.

A table with a flight law adds its parameters and motor-line values as
``READ_ONLY`` ``VALUE`` characteristics, one per ``const float``
``<prefix>_flight_<name>`` of ``<prefix>_table.c``, each with its unit
(``surrogate.export.flight_params``).
"""

from __future__ import annotations

from pathlib import Path
from typing import NamedTuple

import numpy as np

from surrogate import __version__
from surrogate.crossing_table import check_table, fallbacks, policy_codes
from surrogate.crossing_table import provenance as _provenance
from surrogate.errors import InputError
from surrogate.export._common import check_c_prefix
from surrogate.export.cint import IntLayout, int_layout
from surrogate.export.flight_params import flight_a2l
from surrogate.export.interp import policy_midpoints

__all__ = ["a2l_text", "elf_addresses", "ElfSymbol", "check_addresses", "a2l_objects",
           "files"]


#: Bytes of one value of each A2L datatype the objects use.
DATATYPE_BYTES = {"FLOAT32_IEEE": 4, "SWORD": 2, "UBYTE": 1, "SLONG": 4}
#: ASAP2 addresses are 32-bit (``ULONG``): every described object must end below this.
A2L_ADDRESS_LIMIT = 2**32


class ElfSymbol(NamedTuple):
    """One defined symbol of a linked ELF image."""

    address: int
    size_bytes: int
    kind: str  # the ELF symbol type without its STT_ prefix: OBJECT, FUNC, NOTYPE, ...
    address_bits: int  # 32 or 64, the image's ELF class


def elf_addresses(path) -> dict[str, ElfSymbol]:
    """Every defined symbol of the linked ELF file ``path``: address, size, type, address width.

    Raises
    ------
    InputError
        A missing or unreadable file, a relocatable object (not linked), an
        image without data symbols.
    """
    from elftools.common.exceptions import ELFError
    from elftools.elf.elffile import ELFFile
    from elftools.elf.sections import SymbolTableSection

    path = Path(path)
    try:
        with path.open("rb") as fh:
            elf = ELFFile(fh)
            bits, linked = int(elf.elfclass), elf["e_type"] != "ET_REL"
            out = {}
            for sec in elf.iter_sections():
                if isinstance(sec, SymbolTableSection):
                    for sym in sec.iter_symbols():
                        if sym.name and sym["st_shndx"] != "SHN_UNDEF":
                            out[sym.name] = ElfSymbol(
                                int(sym["st_value"]), int(sym["st_size"]),
                                str(sym["st_info"]["type"]).removeprefix("STT_"), bits)
    except FileNotFoundError:
        raise InputError(f"--elf {str(path)!r} does not exist; pass the linked firmware "
                         "image") from None
    except (ELFError, OSError, ValueError, KeyError) as exc:
        raise InputError(f"--elf {str(path)!r} is not a readable ELF file ({exc}); pass the "
                         "linked firmware image") from None
    if not linked:
        raise InputError(f"--elf {str(path)!r} is a relocatable object, whose symbols have no "
                         "addresses yet; pass the linked firmware image")
    if not any(s.kind == "OBJECT" for s in out.values()):
        raise InputError(f"--elf {str(path)!r} has no data symbols; link it without "
                         "stripping the symbol table")
    return out


def _expected_bytes(table, prefix: str) -> dict[str, int]:
    """C symbol -> size in bytes of its array for ``table``."""
    nv, nh = table.vc_m_s.size, table.ho_m.size
    n = {"vc_bp": nv, "ho_bp": nh, "vc_mid": nv - 1, "ho_mid": nh - 1}
    out = {}
    for sym, (kind, dtype) in a2l_objects(prefix).items():
        tail = sym[len(prefix) + 1:].removeprefix("int_")
        out[sym] = DATATYPE_BYTES[dtype] * (n[tail] if kind == "AXIS_PTS" else nv * nh)
    return out


def check_addresses(table, prefix: str, addresses) -> dict[str, int]:
    """The ECU address of every table object in ``addresses``, checked against ``table``.

    ``addresses`` maps C symbols to addresses (int) or to ``ElfSymbol``
    (:func:`elf_addresses`). Raises :class:`~surrogate.errors.InputError`
    when a table symbol is not a data object or its size is not that of the
    table's array, when an object does not fit the 32-bit A2L address, or
    when an image holds part of a generated source file but not all of it.
    """
    P, objs = prefix, a2l_objects(prefix)
    want = _expected_bytes(table, P)
    shape = f"{table.vc_m_s.size} x {table.ho_m.size}"
    found = {}
    for sym in objs:
        if sym not in addresses:
            continue
        entry = addresses[sym]
        if isinstance(entry, ElfSymbol):
            addr, size, bits = entry.address, entry.size_bytes, entry.address_bits
            if entry.kind != "OBJECT":
                raise InputError(f"ELF symbol {sym} is a {entry.kind} symbol, not a data "
                                 "object; link the generated table source, not code of that "
                                 "name")
            if size != want[sym]:
                raise InputError(f"ELF symbol {sym} holds {size} bytes, but the {shape} "
                                 f"table's {sym} has {want[sym]}; the image was linked with "
                                 "another table: pass the ELF built from this table's C export"
                                 " (or the table it was built from)")
        else:
            addr, size, bits = entry, want[sym], 32
        if isinstance(addr, bool) or not isinstance(addr, (int, np.integer)):
            raise InputError(f"address of {sym} must be an integer, got {addr!r}")
        addr = int(addr)
        if addr < 0 or addr + size > A2L_ADDRESS_LIMIT:
            raise InputError(f"ELF symbol {sym} at 0x{addr:X} ({size} bytes) does not fit the "
                             f"32-bit address an A2L gives (the image is {bits}-bit); link the "
                             "tables below 0x100000000")
        found[sym] = addr
    if not found:
        raise InputError(f"the ELF holds none of the table symbols ({P}_cav_table, "
                         f"{P}_int_cav, ...); link {P}_table.c or {P}_table_int.c into it "
                         "or pass the matching --prefix")
    for source, group in ((f"{P}_table.c", [k for k in objs if not k.startswith(f"{P}_int_")]),
                          (f"{P}_table_int.c", [k for k in objs if k.startswith(f"{P}_int_")])):
        held = [k for k in group if k in found]
        missing = [k for k in group if k not in found]
        if held and missing:
            raise InputError(f"the ELF holds {held[0]} but not {missing[0]} of {source}; link "
                             "the whole generated source file (keep its unused arrays, e.g. "
                             "no --gc-sections)")
    return found


def _num(x) -> str:
    return f"{float(x):.9g}"


def a2l_objects(prefix: str) -> dict[str, tuple[str, str]]:
    """C symbol -> (A2L kind, datatype) of every object the A2L describes."""
    P = prefix
    return {
        f"{P}_vc_bp": ("AXIS_PTS", "FLOAT32_IEEE"), f"{P}_ho_bp": ("AXIS_PTS", "FLOAT32_IEEE"),
        f"{P}_vc_mid": ("AXIS_PTS", "FLOAT32_IEEE"), f"{P}_ho_mid": ("AXIS_PTS", "FLOAT32_IEEE"),
        f"{P}_cav_table": ("MAP", "FLOAT32_IEEE"), f"{P}_tau_table": ("MAP", "FLOAT32_IEEE"),
        f"{P}_cav_q16": ("MAP", "SWORD"), f"{P}_tau_q16": ("MAP", "SWORD"),
        f"{P}_feasible": ("MAP", "UBYTE"), f"{P}_policy_table": ("MAP", "UBYTE"),
        f"{P}_int_vc_bp": ("AXIS_PTS", "SLONG"), f"{P}_int_ho_bp": ("AXIS_PTS", "SLONG"),
        f"{P}_int_vc_mid": ("AXIS_PTS", "SLONG"), f"{P}_int_ho_mid": ("AXIS_PTS", "SLONG"),
        f"{P}_int_cav": ("MAP", "SWORD"), f"{P}_int_tau": ("MAP", "SWORD"),
        f"{P}_int_policy": ("MAP", "UBYTE"),
    }


def a2l_text(table, prefix: str = "crossing", addresses: dict | None = None) -> str:
    """The A2L file of the C exports of ``table``.

    Parameters
    ----------
    table : CrossingTable
    prefix : str
        The C symbol prefix of the exports.
    addresses : dict, optional
        C symbol -> ECU address or ``ElfSymbol`` (:func:`elf_addresses`),
        checked by ``check_addresses``. Given, only the generated source
        files found in it are described; without, every address is 0.
    """
    check_c_prefix(prefix, "A2L name")
    check_table(table)
    P = prefix
    objs = a2l_objects(P)
    raw = addresses
    if addresses is not None:
        addresses = check_addresses(table, P, addresses)
        keep = set(addresses)
    else:
        keep = set(objs)
    L = int_layout(table)
    fconv, fobjs = flight_a2l(table, P, raw)
    out = _module_head(table, P) + _conversions(L) + fconv
    out += _Objects(keep, addresses).describe(table, L, P) + fobjs
    out += ["  /end MODULE", "/end PROJECT", ""]
    return "\n".join(out)


def _module_head(table, P: str) -> list[str]:
    prov = _provenance(table)
    cav_fb, tau_fb = fallbacks(table)
    return [
        "ASAP2_VERSION 1 71",
        f'/begin PROJECT {P} "Optimal c_AV and tau tables for step-obstacle crossing"',
        f'  /begin HEADER "surrogate {__version__}; table sha256 {prov["table_sha256"]}"',
        f'    VERSION "{prov["table_sha256"][:16]}"',
        "  /end HEADER",
        f'  /begin MODULE {P} "Lookup tables of {P}_table.c and {P}_table_int.c; X = vc '
        f'(m/s), Y = hO (m); non-finite input fallback c_AV {_num(cav_fb)} N s/mm, tau '
        f'{_num(tau_fb)} N m"',
        '    /begin MOD_COMMON ""',
        "      BYTE_ORDER MSB_LAST",
        "      ALIGNMENT_BYTE 1",
        "      ALIGNMENT_WORD 2",
        "      ALIGNMENT_LONG 4",
        "      ALIGNMENT_FLOAT32_IEEE 4",
        "      ALIGNMENT_FLOAT64_IEEE 8",
        "    /end MOD_COMMON",
    ]


def _conversions(L: IntLayout) -> list[str]:
    """The COMPU_METHODs, verbal tables and record layouts the objects refer to."""
    out: list[str] = []

    def compu(name, long, kind, fmt, unit, extra=""):
        out.extend([f'    /begin COMPU_METHOD {name} "{long}"', f'      {kind} "{fmt}" "{unit}"']
                   + ([f"      {extra}"] if extra else []) + ["    /end COMPU_METHOD"])

    compu("CM_vc_m_s", "vehicle speed", "IDENTICAL", "%8.4", "m/s")
    compu("CM_ho_m", "obstacle height", "IDENTICAL", "%8.6", "m")
    compu("CM_cav_ns_mm", "front longitudinal damping c_AV", "IDENTICAL", "%8.4", "N s/mm")
    compu("CM_tau_nm", "wheel torque tau per wheel", "IDENTICAL", "%8.5", "N m")
    compu("CM_cav_q16", "c_AV int16 code: OFFSET + SCALE q", "LINEAR", "%8.4", "N s/mm",
          f"COEFFS_LINEAR {_num(L.cav.scale)} {_num(L.cav.offset)}")
    compu("CM_tau_q16", "tau int16 code: OFFSET + SCALE q", "LINEAR", "%8.5", "N m",
          f"COEFFS_LINEAR {_num(L.tau.scale)} {_num(L.tau.offset)}")
    compu("CM_vc_q", f"vc in Q{L.vc_frac_bits}", "LINEAR", "%8.4", "m/s",
          f"COEFFS_LINEAR {_num(2.0 ** -L.vc_frac_bits)} 0")
    compu("CM_ho_q", f"hO in Q{L.ho_frac_bits}", "LINEAR", "%8.6", "m",
          f"COEFFS_LINEAR {_num(2.0 ** -L.ho_frac_bits)} 0")
    compu("CM_policy", "torque policy", "TAB_VERB", "%1.0", "-", "COMPU_TAB_REF VT_policy")
    compu("CM_feasible", "cell feasibility", "TAB_VERB", "%1.0", "-",
          "COMPU_TAB_REF VT_feasible")
    out += ['    /begin COMPU_VTAB VT_policy "torque policy" TAB_VERB 2',
            '      0 "hold-speed"', '      1 "constant"', "    /end COMPU_VTAB",
            '    /begin COMPU_VTAB VT_feasible "cell feasibility" TAB_VERB 2',
            '      0 "infeasible"', '      1 "feasible"', "    /end COMPU_VTAB"]
    for dt in ("FLOAT32_IEEE", "SLONG"):
        out += [f"    /begin RECORD_LAYOUT RL_AXIS_{dt}",
                f"      AXIS_PTS_X 1 {dt} INDEX_INCR DIRECT", "    /end RECORD_LAYOUT"]
    for dt in ("FLOAT32_IEEE", "SWORD", "UBYTE"):
        out += [f"    /begin RECORD_LAYOUT RL_MAP_{dt}",
                f"      FNC_VALUES 1 {dt} COLUMN_DIR DIRECT", "    /end RECORD_LAYOUT"]
    return out


class _Objects:
    """The AXIS_PTS and CHARACTERISTIC blocks of the objects in ``keep``."""

    def __init__(self, keep: set, addresses: dict | None):
        self.keep, self.addresses, self.out = keep, addresses, []

    def addr(self, sym: str) -> str:
        return f"0x{int(self.addresses[sym]) if self.addresses else 0:X}"

    def axis(self, sym, long, cm, dt, bp_phys):
        if sym not in self.keep:
            return
        lo, hi = float(np.min(bp_phys)), float(np.max(bp_phys))
        self.out.extend([f'    /begin AXIS_PTS {sym} "{long}" {self.addr(sym)} '
                         f"NO_INPUT_QUANTITY RL_AXIS_{dt} 0 {cm} {bp_phys.size} {_num(lo)} "
                         f"{_num(hi)}", f'      SYMBOL_LINK "{sym}" 0', "    /end AXIS_PTS"])

    def fmap(self, sym, long, cm, dt, z_phys, axes):
        if sym not in self.keep:
            return
        if any(a[0] not in self.keep for a in axes):
            raise InputError(f"the ELF holds {sym} but not its axes {axes[0][0]} and "
                             f"{axes[1][0]}; link the whole generated source file")
        lo, hi = float(np.min(z_phys)), float(np.max(z_phys))
        self.out.append(f'    /begin CHARACTERISTIC {sym} "{long}" MAP {self.addr(sym)} '
                        f"RL_MAP_{dt} 0 {cm} {_num(lo)} {_num(hi)}")
        for ax_sym, ax_cm, ax_bp in axes:
            self.out.extend(["      /begin AXIS_DESCR COM_AXIS NO_INPUT_QUANTITY "
                             f"{ax_cm} {ax_bp.size} {_num(np.min(ax_bp))} {_num(np.max(ax_bp))}",
                             f"        AXIS_PTS_REF {ax_sym}", "      /end AXIS_DESCR"])
        self.out.extend([f'      SYMBOL_LINK "{sym}" 0', "    /end CHARACTERISTIC"])

    def describe(self, table, L: IntLayout, P: str) -> list[str]:
        f32 = np.float32
        vc32 = table.vc_m_s.astype(f32).astype(float)
        ho32 = table.ho_m.astype(f32).astype(float)
        vm32 = policy_midpoints(table.vc_m_s).astype(f32).astype(float)
        hm32 = policy_midpoints(table.ho_m).astype(f32).astype(float)
        self.axis(f"{P}_vc_bp", "vc breakpoints", "CM_vc_m_s", "FLOAT32_IEEE", vc32)
        self.axis(f"{P}_ho_bp", "hO breakpoints", "CM_ho_m", "FLOAT32_IEEE", ho32)
        self.axis(f"{P}_vc_mid", "vc cell boundaries of the policy (midpoints)", "CM_vc_m_s",
                  "FLOAT32_IEEE", vm32)
        self.axis(f"{P}_ho_mid", "hO cell boundaries of the policy (midpoints)", "CM_ho_m",
                  "FLOAT32_IEEE", hm32)
        vq = L.vc_bp_q / 2.0**L.vc_frac_bits
        hq = L.ho_bp_q / 2.0**L.ho_frac_bits
        self.axis(f"{P}_int_vc_bp", f"vc breakpoints, Q{L.vc_frac_bits}", "CM_vc_q", "SLONG",
                  vq)
        self.axis(f"{P}_int_ho_bp", f"hO breakpoints, Q{L.ho_frac_bits}", "CM_ho_q", "SLONG",
                  hq)
        self.axis(f"{P}_int_vc_mid", f"vc cell boundaries of the policy, Q{L.vc_frac_bits}",
                  "CM_vc_q", "SLONG", L.vc_mid_q / 2.0**L.vc_frac_bits)
        self.axis(f"{P}_int_ho_mid", f"hO cell boundaries of the policy, Q{L.ho_frac_bits}",
                  "CM_ho_q", "SLONG", L.ho_mid_q / 2.0**L.ho_frac_bits)
        fa = ((f"{P}_vc_bp", "CM_vc_m_s", vc32), (f"{P}_ho_bp", "CM_ho_m", ho32))
        ia = ((f"{P}_int_vc_bp", "CM_vc_q", vq), (f"{P}_int_ho_bp", "CM_ho_q", hq))
        cav, tau = table.grid("cav_ns_mm").astype(float), table.grid("tau_nm").astype(float)
        pol = policy_codes(table).astype(float)
        self.fmap(f"{P}_cav_table", "optimal c_AV", "CM_cav_ns_mm", "FLOAT32_IEEE", cav, fa)
        self.fmap(f"{P}_tau_table", "optimal wheel torque tau", "CM_tau_nm", "FLOAT32_IEEE",
                  tau, fa)
        self.fmap(f"{P}_cav_q16", "optimal c_AV, int16", "CM_cav_q16", "SWORD", L.cav.values(),
                  fa)
        self.fmap(f"{P}_tau_q16", "optimal tau, int16", "CM_tau_q16", "SWORD", L.tau.values(),
                  fa)
        self.fmap(f"{P}_feasible", "cell feasibility (0: fallback values)", "CM_feasible",
                  "UBYTE", table.grid("feasible").astype(float), fa)
        self.fmap(f"{P}_policy_table", "torque policy (nearest breakpoint, a midpoint goes up)",
                  "CM_policy", "UBYTE", pol, fa)
        self.fmap(f"{P}_int_cav", "optimal c_AV, integer-only lookup", "CM_cav_q16", "SWORD",
                  L.cav.values(), ia)
        self.fmap(f"{P}_int_tau", "optimal tau, integer-only lookup", "CM_tau_q16", "SWORD",
                  L.tau.values(), ia)
        self.fmap(f"{P}_int_policy", "torque policy, integer-only lookup (nearest breakpoint, "
                  "a midpoint goes up)", "CM_policy", "UBYTE", pol, ia)
        return self.out


def files(table, prefix: str = "crossing", *, addresses=None, fits=None) -> dict[str, str]:
    """File name -> text of the ``a2l`` format."""
    return {f"{prefix}_table.a2l": a2l_text(table, prefix, addresses)}
