"""Bullet's C API inside the installed pybullet module, for the compiled step loop.

pybullet's C module exports Bullet's client API (``b3SubmitClientCommandAndWaitStatus``,
``b3GetJointState``, ...) and keeps the handle of each client it connected in a
module-local array, ``sPhysicsClients1``, indexed by the ``physicsClientId``. The
array is not exported, but the module's ELF symbol table names it: its address is
its symbol value plus the module's load bias (the run-time address of an exported
function less that function's symbol value). :func:`locate` finds both and the
functions' addresses (:func:`surrogate.sim._b3calls.bullet_api` checks them);
:func:`client_handle` reads one client's handle. :func:`c_call` calls such an
address from numba-compiled code (an address, not a ctypes object, so the compiled
code caches across processes).

Without a symbol table (a stripped build) or with a different layout, :func:`locate`
says why.
"""

from __future__ import annotations

import ctypes
import struct

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from surrogate._pybullet import pybullet as p

__all__ = ["FUNCTIONS", "locate", "client_handle", "c_call", "CMD_ACTUAL_STATE_DONE",
           "CMD_MASS_MATRIX_DONE", "CONTROL_MODE_TORQUE"]

#: The C functions the compiled loop calls, in the order of :func:`bullet_api`'s array.
FUNCTIONS = (
    "b3CanSubmitCommand", "b3SubmitClientCommandAndWaitStatus", "b3GetStatusType",
    "b3RequestActualStateCommandInit", "b3GetJointState", "b3JointControlCommandInit2",
    "b3JointControlSetDesiredForceTorque", "b3InitStepSimulationCommand",
    "b3CalculateMassMatrixCommandInit", "b3CalculateMassMatrixSetFlags",
    "b3GetStatusMassMatrix", "b3InitPhysicsParamCommand", "b3PhysicsParamSetTimeStep",
)
#: Status types of SharedMemoryPublic.h's EnumSharedMemoryServerStatus, and the torque
#: control mode of its EnumControlMode (checked against pybullet's own constant).
CMD_ACTUAL_STATE_DONE, CMD_MASS_MATRIX_DONE = 21, 37
CONTROL_MODE_TORQUE = 1
_TABLE = "sPhysicsClients1"
_MAX_CLIENTS = 1024
_ANCHOR = "b3CanSubmitCommand"
_STT_OBJECT, _STT_FUNC = 1, 2
#: what :func:`surrogate.sim._b3calls.bullet_api` found: "addrs" and "table"
_state: dict = {}


def _elf_symbols(path: str, names: tuple[str, ...]) -> dict[str, tuple[int, int, int]]:
    """(value, size, type) of each of ``names`` defined in the .symtab of the ELF64 file
    ``path``."""
    with open(path, "rb") as fh:
        head = fh.read(64)
        if head[:4] != b"\x7fELF" or head[4] != 2 or head[5] != 1:
            return {}
        shoff, = struct.unpack_from("<Q", head, 0x28)
        shentsize, shnum = struct.unpack_from("<HH", head, 0x3A)
        fh.seek(shoff)
        sections = [struct.unpack_from("<IIQQQQIIQQ", fh.read(shentsize))
                    for _ in range(shnum)]
        symtab = next((s for s in sections if s[1] == 2), None)  # SHT_SYMTAB
        if symtab is None:
            return {}
        strtab = sections[symtab[6]]
        fh.seek(strtab[4])
        strings = fh.read(strtab[5])
        fh.seek(symtab[4])
        raw = fh.read(symtab[5])
    syms = np.frombuffer(raw, dtype=np.dtype([("name", "<u4"), ("info", "u1"), ("other", "u1"),
                                              ("shndx", "<u2"), ("value", "<u8"),
                                              ("size", "<u8")]))
    out = {}
    for name in names:
        at = strings.find(b"\0" + name.encode() + b"\0")
        hits = np.flatnonzero(syms["name"] == at + 1) if at >= 0 else ()
        # defined in this file only (section index not SHN_UNDEF): a symbol that lives in
        # another shared library has no address of its own here
        if len(hits) == 1 and syms["shndx"][hits[0]] != 0:
            k = hits[0]
            out[name] = (int(syms["value"][k]), int(syms["size"][k]), int(syms["info"][k]) & 0xF)
    return out


def locate():
    """(function addresses, address of the handle table), or a reason string."""
    if p.TORQUE_CONTROL != CONTROL_MODE_TORQUE:
        return "pybullet's TORQUE_CONTROL is not Bullet's CONTROL_MODE_TORQUE"
    lib = ctypes.CDLL(p.__file__)
    try:
        addrs = np.array([ctypes.cast(getattr(lib, n), ctypes.c_void_p).value
                          for n in FUNCTIONS], dtype=np.int64)
    except AttributeError as exc:
        return f"the pybullet module exports no {exc}"
    syms = _elf_symbols(p.__file__, (_TABLE, _ANCHOR))
    if _TABLE not in syms or _ANCHOR not in syms:
        return f"the pybullet module's symbol table has no {_TABLE}"
    if syms[_TABLE][1] != 8 * _MAX_CLIENTS or syms[_TABLE][2] != _STT_OBJECT:
        return f"{_TABLE} is not an array of {_MAX_CLIENTS} handles"
    if syms[_ANCHOR][2] != _STT_FUNC:
        return f"{_ANCHOR} is not a function of the module"
    bias = int(addrs[FUNCTIONS.index(_ANCHOR)]) - syms[_ANCHOR][0]
    return addrs, bias + syms[_TABLE][0]


def client_handle(client: int) -> int:
    """The C handle of pybullet client ``client`` (0: not connected, or no C API)."""
    table = _state.get("table")
    if table is None or not 0 <= client < _MAX_CLIENTS:
        return 0
    return ctypes.c_void_p.from_address(table + 8 * client).value or 0


_IR = {"p": ir.IntType(64), "i": ir.IntType(32), "d": ir.DoubleType(), "v": ir.VoidType()}
_NB = {"p": types.int64, "i": types.int32, "d": types.float64, "v": types.none}


def c_call(sig: str):
    """A numba intrinsic ``f(address, *args)`` calling the C function at ``address``.

    ``sig`` is ``"<result>:<args>"`` in the letters ``p`` (pointer, passed and
    returned as int64; an array argument passes its data pointer), ``i`` (int),
    ``d`` (double), ``v`` (void result).
    """
    res, args = sig.split(":")
    fnty = ir.FunctionType(_IR[res], [_IR[a] for a in args])

    def codegen(context, builder, signature, llargs):
        fn = builder.inttoptr(llargs[0], fnty.as_pointer())
        values = []
        for kind, ty, val in zip(args, signature.args[1:], llargs[1:], strict=True):
            if isinstance(ty, types.Array):
                data = context.make_array(ty)(context, builder, val).data
                values.append(builder.ptrtoint(data, _IR["p"]))
            else:
                values.append(context.cast(builder, val, ty, _NB[kind]))
        out = builder.call(fn, values)
        return context.get_dummy_value() if res == "v" else out

    def typed(address, *argtys):
        return _NB[res](address, *argtys), codegen

    n = len(args)
    if n == 1:
        return intrinsic(lambda typingctx, address, a: typed(address, a))
    if n == 2:
        return intrinsic(lambda typingctx, address, a, b: typed(address, a, b))
    if n == 3:
        return intrinsic(lambda typingctx, address, a, b, c: typed(address, a, b, c))
    return intrinsic(lambda typingctx, address, a, b, c, d: typed(address, a, b, c, d))
