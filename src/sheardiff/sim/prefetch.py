"""Software prefetch: ask the CPU to start loading a row of an array before the kernel needs it.

The event loop of :func:`.collide.drift` processes events in time order, which is random in
space: each event reads a dozen per-particle arrays of its particles at addresses that are
cold at large N (the arrays of 250 k particles are far larger than the caches). The next event
is, most of the time, the earliest child of the calendar's root, known before the present event
is processed; :func:`prefetch_row` on its rows lets those loads overlap with the present event's
work instead of waiting at the start of the next one. A prefetch is a hint (LLVM's
``llvm.prefetch``, read, high locality, data cache): it changes no value, so trajectories stay
the same to the bit. Measured in ``benchmarks/README.md`` (0.6.9).

Under ``NUMBA_DISABLE_JIT=1`` the kernels run as plain Python and :func:`prefetch_row` is a
function that does nothing.
"""
from __future__ import annotations

from numba import config

__all__ = ["prefetch_row"]


def _prefetch_row_python(arr, i):
    """Plain-Python stand-in (``NUMBA_DISABLE_JIT=1``): a hint has nothing to do."""
    return None


def _compiled_prefetch_row():
    from llvmlite import ir
    from numba import types
    from numba.core import cgutils
    from numba.extending import intrinsic

    i8_ptr = ir.IntType(8).as_pointer()
    # the intrinsic is overloaded on its pointer type: "p0" with opaque pointers, "p0i8" with typed ones
    name = "llvm.prefetch.p0" if str(i8_ptr) == "ptr" else "llvm.prefetch.p0i8"

    @intrinsic
    def prefetch_row(typingctx, arr, i):
        """Prefetch the cache line of ``arr[i]`` (of ``arr[i, 0, ...]`` for a row of an n-d array).

        arr : a numba array; i : an integer row index, in range (not checked: a hint past the end
        of an array would still not fault, but says nothing useful). Returns nothing."""
        if not isinstance(arr, types.Array) or not isinstance(i, types.Integer):
            return None
        sig = types.void(arr, i)

        def codegen(context, builder, signature, args):
            arr_t, i_t = signature.args
            ary = context.make_array(arr_t)(context, builder, args[0])
            row = context.cast(builder, args[1], i_t, types.intp)  # (an int32 id from the rows as well)
            zero = context.get_constant(types.intp, 0)
            ptr = cgutils.get_item_pointer(context, builder, arr_t, ary, [row] + [zero] * (arr_t.ndim - 1),
                                           wraparound=False, boundscheck=False)
            i32 = ir.IntType(32)
            fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8_ptr, i32, i32, i32]),
                                                name)
            # (address, 0 = read, 3 = keep in all cache levels, 1 = data cache)
            builder.call(fn, [builder.bitcast(ptr, i8_ptr), ir.Constant(i32, 0), ir.Constant(i32, 3),
                              ir.Constant(i32, 1)])
            return context.get_dummy_value()

        return sig, codegen

    return prefetch_row


prefetch_row = _prefetch_row_python if config.DISABLE_JIT else _compiled_prefetch_row()
