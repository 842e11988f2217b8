"""``fma(a, b, c)``: a * b + c rounded once, in compiled kernels (LLVM's fma), for
those that round as numpy's small matrix products do (OpenBLAS's kernels chain
fused multiply-adds)."""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic


@intrinsic
def fma(typingctx, a, b, c):  # pragma: no cover - compiled
    """a * b + c rounded once (call it with three floats; ``typingctx`` is numba's)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        fnty = ir.FunctionType(ir.DoubleType(), [ir.DoubleType()] * 3)
        fused = cgutils.get_or_insert_function(builder.module, fnty, "llvm.fma.f64")
        return builder.call(fused, args)

    return sig, codegen
