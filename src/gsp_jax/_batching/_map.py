"""Batching: many states through one per-state program, with ``jax.vmap``'s contract and
faster.

Every batched route of the library goes through this module: the custom vmap rule behind
``jax.vmap(actuator_forces)`` (`vmap_in_blocks`), the compiled batch calls (`map_batch`:
forces, analyses, sweeps over states and platforms) and the sharding over devices (chunked
calls with a progress bar are ``_chunks``'s). It chooses the evaluator:

* ``"vmap"``: ``jax.vmap`` of the per-state program over blocks of `BLOCK` states (one
  block's temporaries stay in cache, and memory is bounded);
* ``"entrywise"``: the per-state program traced once and evaluated entry by entry over blocks of
  `ENTRYWISE_BLOCK` states (`gsp_jax._batching._entrywise`), its derivatives those of the
  vmapped blocks (a ``custom_jvp``). A program outside its subset falls back to ``"vmap"`` with
  an [`EntrywiseFallbackWarning`][gsp_jax.EntrywiseFallbackWarning] naming the primitives, or raises
  under ``strict=True``;
* ``"auto"`` (default): entrywise for batches of at least `ENTRYWISE_MIN_STATES` states
  where the program is in the subset, else vmap, silently (the tests check that every per-state
  force program the library ships is entrywise). The entrywise program takes longer to compile
  and runs several times faster, which a small batch does not pay back; for the force analyses,
  whose entrywise form compiles seconds longer, the bar is `HEAVY_ENTRYWISE_MIN_STATES` except
  where the command line keeps compiled programs across runs (`entrywise_threshold`).

Either way the values are vmap's, up to the order of sums.

Blocks, chunks, device shards and process pieces (`gsp_jax._batching._processes`) all cut
a batch by one padding policy (`gsp_jax._batching._pieces`): no filler state is ever
invented. An eager batch of up to `SHARED_SIZE_MAX_STATES` states is padded by it to a size
of a few per octave, and at least `SMALLEST_BUCKET` (`gsp_jax._batching._buckets`), so that
batches of nearby sizes, and all small ones, run one compiled program.
"""

import warnings
from functools import cache, partial
from typing import Literal

import jax
import jax.numpy as jnp
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

from .._checks import is_concrete
from . import _buckets, _entrywise, _processes
from . import _programs as programs
from ._buckets import SMALLEST_BUCKET, bucket_size, cut, flat, padded, unflat
from ._pieces import piece_layout, piece_rows, pieces_for

Backend = Literal["auto", "vmap", "entrywise"]
BACKENDS = ("auto", "vmap", "entrywise")

#: States per vmapped block.
BLOCK = 8192

#: States per block of the entrywise evaluation: large enough that the loop over blocks costs
#: nothing, small enough to bound the memory of a block's entries (the sizes tried are in
#: ``benchmarks/results_float64.md``).
ENTRYWISE_BLOCK = 131072

#: Batches smaller than this are mapped with vmap under ``backend="auto"``: the entrywise
#: program takes about a second more to compile, and below this size vmap's run takes tens of
#: milliseconds at most (measured in ``benchmarks/results_float64.md``), so compilation is
#: what a user of a small batch waits for.
ENTRYWISE_MIN_STATES = 4096

#: The same for programs whose entrywise form compiles seconds longer (``compile_heavy``: the
#: force analyses, 3.5–4.7 s more than vmapped for about 1.8 µs saved per state, so that one
#: call pays from about 2e6 states), unless the command line keeps compiled programs across
#: runs (`gsp_jax.cli._compile_cache`), which pays that compilation once per installation.
HEAVY_ENTRYWISE_MIN_STATES = 1_000_000


class EntrywiseFallbackWarning(UserWarning):
    """The entrywise evaluation was asked for, and the program uses a primitive outside its
    subset: the batch is mapped with vmap instead (same values, slower)."""


def check_backend(backend) -> None:
    if backend not in BACKENDS:
        raise ValueError(f"backend: expected one of {BACKENDS}, got {backend!r}")


def in_blocks(one, batched: list, out_shapes: list, n: int, most: int) -> list:
    """``one`` (a list of arrays -> a list of arrays) on equal blocks of even size, at most
    ``most``, of the leading axis of every array in ``batched``, assembled into outputs
    ``(n, *shape)`` for each of ``out_shapes``; blocks as in `piece_rows`, by dynamic
    slices (nothing copied) rather than gathers."""
    count, size = piece_layout(n, most, even=True)
    if size > n:  # one block, larger than the batch: completed with copies of the last state
        rows = piece_rows(n, 1, size)
        return [y[:n] for y in one([x[rows] for x in batched])]
    if count == 1:
        return one(batched)

    def body(i, outs):
        start = jnp.minimum(i * size, n - size)
        ys = one([jax.lax.dynamic_slice_in_dim(x, start, size) for x in batched])
        pairs = zip(outs, ys, strict=True)
        return [jax.lax.dynamic_update_slice_in_dim(o, y, start, 0) for o, y in pairs]

    init = [jnp.zeros((n, *s.shape), s.dtype) for s in out_shapes]
    return jax.lax.fori_loop(0, count, body, init)


def unbatched(tree):
    """The ``in_batched`` flags of a pytree shared by every state: False at each leaf."""
    return jax.tree_util.tree_map(lambda _: False, tree)


def _per_state_program(fn, in_batched, args):
    """``fn`` traced for one state: its jaxpr, the output structure, and the argument leaves
    split by whether they are batched."""
    leaves, tree = jax.tree_util.tree_flatten(args)
    flags = jax.tree_util.tree_leaves(in_batched)
    if len(flags) != len(leaves):
        raise ValueError("in_batched: expected one flag per leaf of args")

    def call(full):
        return fn(*jax.tree_util.tree_unflatten(tree, full))

    per_state = [
        jax.ShapeDtypeStruct(x.shape[1:] if b else x.shape, x.dtype)
        for x, b in zip(leaves, flags, strict=True)
    ]
    closed, out_shapes = jax.make_jaxpr(lambda *xs: call(list(xs)), return_shape=True)(*per_state)
    return closed, out_shapes, leaves, flags, call


def evaluator(fn, in_batched, args, backend: Backend = "auto") -> tuple[str, frozenset]:
    """Which evaluator `map_states` uses for ``fn`` on ``args`` (``"entrywise"`` or
    ``"vmap"``) given a batch of at least `ENTRYWISE_MIN_STATES` states, and the
    primitives of ``fn`` outside the entrywise subset."""
    check_backend(backend)
    closed = _per_state_program(fn, in_batched, jax.tree_util.tree_map(jnp.asarray, args))[0]
    missing = frozenset(_entrywise.unsupported(closed.jaxpr))
    return ("vmap" if backend == "vmap" or missing else "entrywise"), missing


def map_states(
    fn,
    in_batched,
    args,
    *,
    backend: Backend = "auto",
    strict: bool = False,
    small: bool | None = None,
    compile_heavy: bool = False,
):
    """``jax.vmap(fn)`` over the leading axis of the leaves of ``args`` flagged in
    ``in_batched`` (a matching pytree of bools; the others are shared), by the evaluator that
    ``backend`` chooses (see the module docstring), in blocks. ``small``: the batch counts as
    small for ``backend="auto"`` (default: these states are fewer than `entrywise_threshold`;
    a caller mapping part of a batch, or a padded one, says so for the whole);
    ``compile_heavy`` as in `HEAVY_ENTRYWISE_MIN_STATES`. Call inside ``jit``."""
    check_backend(backend)
    closed, out_shapes, leaves, flags, call = _per_state_program(fn, in_batched, args)
    out_leaves, out_tree = jax.tree_util.tree_flatten(out_shapes)
    n = next(x for x, b in zip(leaves, flags, strict=True) if b).shape[0]

    def batched_of(full):
        return [x for x, b in zip(full, flags, strict=True) if b]

    def with_batched(values, full):
        values = iter(values)
        return [next(values) if b else x for x, b in zip(full, flags, strict=True)]

    def vmapped(*full):
        def one(values):
            axes = [0 if b else None for b in flags]
            out = jax.vmap(lambda *xs: call(list(xs)), in_axes=axes)(*with_batched(values, full))
            return jax.tree_util.tree_leaves(out)

        return in_blocks(one, batched_of(full), out_leaves, n, BLOCK)

    missing = _entrywise.unsupported(closed.jaxpr) if backend != "vmap" else set()
    if missing and backend == "entrywise":
        name = getattr(fn, "__qualname__", repr(fn))
        message = (
            f"entrywise evaluation of {name}: primitives {sorted(missing)} are outside the "
            "supported subset (see the documentation's Performance page, design choices)"
        )
        if strict:
            raise ValueError(message)
        warnings.warn(message + "; mapped with vmap instead", EntrywiseFallbackWarning, 3)
    if small is None:
        small = n < entrywise_threshold(compile_heavy)
    if backend == "vmap" or missing or (backend == "auto" and small):
        return jax.tree_util.tree_unflatten(out_tree, vmapped(*leaves))

    def entrywise(*full):
        def one(values):
            size = values[0].shape[0]
            entries = _entrywise.batch_entries(values)
            inputs = [
                x if b else _entrywise.shared_entries(x)
                for x, b in zip(with_batched(entries, full), flags, strict=True)
            ]
            outs = _entrywise.evaluate(closed.jaxpr, closed.consts, inputs)
            return [
                _entrywise.stack_entries(o, size, s.dtype)
                for o, s in zip(outs, out_leaves, strict=True)
            ]

        return in_blocks(one, batched_of(full), out_leaves, n, ENTRYWISE_BLOCK)

    fast = jax.custom_jvp(entrywise)
    fast.defjvp(lambda primals, tangents: jax.jvp(vmapped, primals, tangents))
    return jax.tree_util.tree_unflatten(out_tree, fast(*leaves))


def entrywise_threshold(compile_heavy: bool = False) -> int:
    """The least batch ``backend="auto"`` evaluates entrywise (`ENTRYWISE_MIN_STATES`, or
    `HEAVY_ENTRYWISE_MIN_STATES` for a ``compile_heavy`` program outside the command line's
    kept programs)."""
    if compile_heavy and not programs.keeping_programs():
        return max(ENTRYWISE_MIN_STATES, HEAVY_ENTRYWISE_MIN_STATES)
    return ENTRYWISE_MIN_STATES


@cache
def _compiled_rule(fn, treedef, flags: tuple[bool, ...], backend: str):
    """The vmap rule's work for ``fn``, jitted once per argument structure: an eager
    ``jax.vmap`` would otherwise dispatch the entrywise evaluation one small operation at a
    time."""

    def run(*leaves):
        args = jax.tree_util.tree_unflatten(treedef, leaves)
        in_batched = jax.tree_util.tree_unflatten(treedef, list(flags))
        return map_states(fn, in_batched, args, backend=backend)

    return jax.jit(run)


@cache
def vmap_in_blocks(fn, backend: Backend = "auto", check=None):
    """``fn`` (a per-state function of positional pytrees) such that ``jax.vmap`` maps it by
    `map_states` instead of vectorising it over the whole batch at once; its derivatives
    are those of ``fn`` itself (forward and reverse mode, any order). ``fn`` must be hashable
    and stable (a module-level function, or a partial kept in a module-level table): the
    wrapper and its compiled rules are cached by it.

    ``check(axis_size, in_batched, args, out)``, if given, runs after an eager ``jax.vmap``
    (every argument concrete), as an eager single-state call runs its checks; under ``jit``
    the values are not known and it does not run."""

    @jax.custom_batching.custom_vmap
    def blocked(*args):
        return fn(*args)

    @blocked.def_vmap
    def _rule(axis_size, in_batched, *args):
        leaves, treedef = jax.tree_util.tree_flatten(args)
        flags = tuple(jax.tree_util.tree_leaves(in_batched))
        out = _compiled_rule(fn, treedef, flags, backend)(*leaves)
        if check is not None and is_concrete(args, out):
            check(axis_size, in_batched, args, out)
        return out, True

    @jax.custom_jvp
    def wrapped(*args):
        return blocked(*args)

    @wrapped.defjvp
    def _jvp(primals, tangents):
        return jax.jvp(fn, primals, tangents)

    return wrapped


@partial(
    jax.jit,
    static_argnames=("fn", "platform_axis", "batch_shape", "backend", "small", "compile_heavy"),
)
def kernel(
    fn,
    platform,
    states,
    shared,
    kept,
    *,
    platform_axis,
    batch_shape,
    backend,
    small,
    compile_heavy=False,
):
    """Flatten the states, map ``fn`` over them (`map_states`, ``small`` as there), vmap
    over a leading platform axis if asked, and give the results the shape ``batch_shape``, in
    one compiled call (flattening and reshaping eagerly would copy every array).

    ``states``: arrays ``(*batch_shape, k)`` (or broadcastable to it), or flat ``(M, k)`` in
    pieces whose results ``kept`` picks (sharded over devices)."""
    lead_shape = batch_shape if kept is None else (states[0].shape[0],)
    states = tuple(flat(x, lead_shape) for x in states)

    def over_states(pl):
        in_batched = (unbatched(pl), tuple(True for _ in states), unbatched(shared))
        options = dict(backend=backend, small=small, compile_heavy=compile_heavy)
        return map_states(fn, in_batched, (pl, states, shared), **options)

    out = jax.vmap(over_states)(platform) if platform_axis else over_states(platform)
    lead = 1 if platform_axis else 0

    def restore(x):
        if kept is not None:
            x = jnp.take(x, kept, axis=lead)
        return unflat(x, lead, batch_shape)

    return jax.tree_util.tree_map(restore, out)


def _shard(states: tuple, batch_shape: tuple) -> tuple[tuple, np.ndarray]:
    """The states flattened, cut into one piece per device (`pieces_for`) and placed
    with ``NamedSharding(Mesh(devices, ("batch",)), PartitionSpec("batch"))``; and the
    positions whose results the states keep."""
    devices = jax.local_devices()
    rows, kept = pieces_for(int(np.prod(batch_shape, dtype=int)), len(devices))
    sharding = NamedSharding(Mesh(np.array(devices), ("batch",)), PartitionSpec("batch"))
    placed = tuple(jax.device_put(flat(x, batch_shape)[rows.reshape(-1)], sharding) for x in states)
    return placed, kept


def map_batch(
    fn,
    platform,
    states: tuple,
    shared,
    *,
    platform_axis: bool = False,
    backend: Backend = "auto",
    compile_heavy: bool = False,
):
    """``fn(platform, state, shared)`` for every state of a batch, compiled once per shape
    (for an eager batch of at most `SHARED_SIZE_MAX_STATES` states, once per `bucket_size`).

    Args:
        fn: the per-state program; hashable and stable (it is a static argument of ``jit``).
        platform: a [`Platform`][gsp_jax.Platform], or a batch of them along a leading axis
            (``platform_axis=True``; results then lead with that axis).
        states: a tuple of arrays ``(*batch, k)``, the first giving the batch's shape, the
            others broadcastable to it; ``fn`` gets one row of each.
        shared: a pytree shared by every state.
        backend: the evaluator (see the module docstring).
        compile_heavy: ``fn``'s entrywise form compiles seconds longer than its vmapped one
            (see `HEAVY_ENTRYWISE_MIN_STATES`).

    With several devices, the states are cut into one piece per device and sharded over them;
    with several processes (``jax.distributed``), into one piece per process first
    (`gsp_jax._batching._processes`).
    """
    check_backend(backend)
    batch_shape = tuple(states[0].shape[:-1])
    if 0 in batch_shape:  # no state: the results' structure, empty
        return _empty(fn, platform, states, shared, batch_shape, platform_axis)
    n = int(np.prod(batch_shape, dtype=int))
    small = n < entrywise_threshold(compile_heavy)  # judged on the whole batch
    options = dict(
        platform_axis=platform_axis, backend=backend, small=small, compile_heavy=compile_heavy
    )
    if not _processes.split_between_processes(batch_shape, platform, states, shared):
        return _on_devices(fn, platform, states, shared, batch_shape, **options)
    rows, kept = _processes.process_rows(n)
    mine = tuple(flat(jnp.asarray(x), batch_shape)[rows] for x in states)
    local = _on_devices(fn, platform, mine, shared, (len(rows),), **options)
    lead = 1 if platform_axis else 0

    def restore(x):
        return jnp.asarray(unflat(np.take(x, kept, axis=lead), lead, batch_shape))

    return jax.tree_util.tree_map(restore, _processes.gather_pieces(local, lead))


def _on_devices(fn, platform, states, shared, batch_shape, **options):
    """`map_batch` on this process's devices: sharded over several; on one, an eager batch of
    at most `SHARED_SIZE_MAX_STATES` states padded to its `bucket_size` first."""
    n = int(np.prod(batch_shape, dtype=int))
    if len(jax.local_devices()) > 1 and batch_shape:
        states, kept = _shard(states, batch_shape)
        return kernel(fn, platform, states, shared, kept, batch_shape=batch_shape, **options)
    if not is_concrete(platform, states, shared):  # traced: the caller's program has the shape
        return kernel(fn, platform, states, shared, None, batch_shape=batch_shape, **options)
    # Every platform of a batch of them computes every padded state: no floor there.
    size = bucket_size(n, smallest=1 if options["platform_axis"] else SMALLEST_BUCKET)
    if (size == n and batch_shape == (n,)) or n > _buckets.SHARED_SIZE_MAX_STATES:
        return _eager_kernel(fn, platform, states, shared, batch_shape, **options)
    padded_states = padded(states, batch_shape=batch_shape, size=size)
    out = _eager_kernel(fn, platform, padded_states, shared, (size,), **options)
    return cut(out, lead=1 if options["platform_axis"] else 0, batch_shape=batch_shape)


def _eager_kernel(fn, platform, states, shared, batch_shape, **options):
    """`kernel` on concrete arguments; under the command line, traced once per installation
    (see `gsp_jax.cli._compile_cache`)."""
    name = programs.stable_name(fn) if programs.keeping_programs() else None
    if name is None:
        return kernel(fn, platform, states, shared, None, batch_shape=batch_shape, **options)

    def program(pl, st, sh):
        return kernel(fn, pl, st, sh, None, batch_shape=batch_shape, **options)

    static = (name, batch_shape, sorted(options.items()))
    return programs.call_program("kernel", program, platform, states, shared, static=static)


def _empty(fn, platform, states, shared, batch_shape, platform_axis):
    """What `map_batch` gives for a batch with no state: arrays ``(*batch_shape, ...)``
    (after the platform axis, if any) of the per-state results' shapes and dtypes."""
    one = tuple(jax.ShapeDtypeStruct((1, x.shape[-1]), x.dtype) for x in states)

    def call(*rows):
        options = dict(platform_axis=platform_axis, batch_shape=(1,), backend="vmap", small=True)
        return kernel(fn, platform, rows, shared, None, **options)

    lead = 1 if platform_axis else 0

    def empty(s):
        return jnp.zeros((*s.shape[:lead], *batch_shape, *s.shape[lead + 1 :]), s.dtype)

    return jax.tree_util.tree_map(empty, jax.eval_shape(call, *one))
