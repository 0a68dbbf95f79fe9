"""The command line's persistent compilation cache: JAX writes each compiled program to a
folder and reads it back in the next run, so a command compiles its programs once per
installation rather than once per run.

Only the ``gsp-jax`` command turns it on (an application may set JAX's configuration; the
library never does). Where: ``--cache-dir DIR``, else the environment variable
`CACHE_ENV`, else the user's cache folder (`default_cache_dir`); ``--no-cache`` or
an empty `CACHE_ENV` turns it off. A cache already configured for JAX itself
(``JAX_COMPILATION_CACHE_DIR``) is left as it is.

Compiling is not all a run repeats: tracing the Python functions into a program costs seconds
too. So the command line's few large programs go through `cached_call`, which keeps each
traced program (``jax.export``) beside the compiled ones and calls it in the next run without
tracing. Its key is everything the program depends on: the library's own source, the JAX
version, the backend, x64, the arguments' shapes, dtypes and structure, and the caller's
static options; anything else about a program read back (a damaged file) means tracing anew.
"""

import functools
import hashlib
import os
import pickle
import sys
from pathlib import Path

from .._batching._memory import release_freed_memory
from .._batching._programs import keep_programs_with

#: Environment variable naming the cache folder ("" turns the cache off).
CACHE_ENV = "GSP_JAX_CACHE_DIR"


def default_cache_dir(environ=os.environ) -> Path:
    """``$XDG_CACHE_HOME/gsp_jax`` (``~/.cache/gsp_jax``) on Linux and other POSIX systems,
    ``~/Library/Caches/gsp_jax`` on macOS, ``%LOCALAPPDATA%\\gsp_jax`` on Windows."""
    if sys.platform == "win32" and environ.get("LOCALAPPDATA"):
        return Path(environ["LOCALAPPDATA"]) / "gsp_jax"
    if sys.platform == "darwin":
        return Path.home() / "Library" / "Caches" / "gsp_jax"
    base = environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "gsp_jax"


def cache_dir(option: str | None, disabled: bool, environ=os.environ) -> Path | None:
    """The folder the command line caches compiled programs in, or None for no cache."""
    if disabled:
        return None
    if option is not None:
        return Path(option).expanduser()
    if CACHE_ENV in environ:
        return Path(environ[CACHE_ENV]).expanduser() if environ[CACHE_ENV] else None
    return default_cache_dir(environ)


def use_compile_cache(folder: Path | None) -> Path | None:
    """Turn JAX's persistent compilation cache on in ``folder`` (every program, however quick
    to compile: the command line's are many and small). Returns the folder used, or None if
    none (no folder given, JAX's own cache already set, or the folder cannot be made: then
    the command runs uncached and says why on stderr)."""
    import jax  # here: the command line's --help should not wait for it

    if folder is None or jax.config.jax_compilation_cache_dir:
        return None
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        print(f"gsp-jax: warning: no compilation cache ({err})", file=sys.stderr)
        return None
    jax.config.update("jax_compilation_cache_dir", str(folder))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
    jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
    global programs_folder
    programs_folder = folder / "programs"
    return folder


#: Folder of the traced programs, set by `use_compile_cache` (None: not kept).
programs_folder: Path | None = None


def keeping_programs() -> bool:
    """Whether `cached_call` keeps traced programs (the command line's cache is on)."""
    return programs_folder is not None


def stable_name(fn) -> str | None:
    """A description of ``fn`` that names the same program in every run: a module-level
    function, or a ``functools.partial`` of one with keywords of plain values (str, int,
    float, bool, None). None for anything else (a closure, a lambda, a bound method), whose
    program a name cannot vouch for."""
    plain = (str, int, float, bool, type(None))
    if isinstance(fn, functools.partial):
        inner = stable_name(fn.func)
        if inner is None or fn.args or not all(isinstance(v, plain) for v in fn.keywords.values()):
            return None
        return f"{inner}({sorted(fn.keywords.items())!r})"
    qualname = getattr(fn, "__qualname__", "")
    module = sys.modules.get(getattr(fn, "__module__", None) or "")
    if not qualname or "<" in qualname or getattr(fn, "__closure__", None):
        return None
    if module is None or getattr(module, qualname, None) is not fn:
        return None
    return f"{module.__name__}.{qualname}"


@functools.cache
def _source_digest() -> str:
    """The library's own sources, read once per process."""
    digest = hashlib.sha256()
    for path in sorted(Path(__file__).parents[1].rglob("*.py")):
        digest.update(path.relative_to(Path(__file__).parents[1]).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _key(name, static, leaves, in_tree) -> str:
    import jax
    import jaxlib

    parts = [
        name,
        repr(static),
        str(in_tree),
        jax.__version__,
        jaxlib.__version__,
        jax.default_backend(),
        str(jax.config.jax_enable_x64),
        _source_digest(),
    ]
    parts += [f"{jax.numpy.shape(x)}{jax.numpy.result_type(x)}" for x in leaves]
    return hashlib.sha256("\n".join(parts).encode()).hexdigest()[:24]


#: Programs this process has read or traced, by file: a jitted call of each and its output
#: structure, so a batch done in chunks reads and deserialises its program once.
loaded: dict = {}


def cached_call(name: str, fn, *args, static=()):
    """``fn(*args)``, with ``fn`` traced at most once per installation while the command
    line's cache is on (`use_compile_cache`); otherwise simply ``jax.jit(fn)(*args)``.

    Args:
        name: the program's name (its files' prefix).
        fn: a pure function of array pytrees ``args``; every option it closes over that
            changes the program must be in ``static``.
        args: pytrees of arrays (NumPy or JAX) and Python scalars.
        static: hashable description (by ``repr``) of what ``fn`` closes over.
    """
    import jax

    if programs_folder is None:
        return jax.jit(fn)(*args)
    leaves, in_tree = jax.tree.flatten(args)
    path = programs_folder / f"{name}-{_key(name, static, leaves, in_tree)}.bin"
    if path not in loaded:
        loaded[path] = _load_or_trace(path, fn, leaves, in_tree)
    call, out_tree = loaded[path]
    return jax.tree.unflatten(out_tree, call(*leaves))


def _load_or_trace(path: Path, fn, leaves, in_tree):
    """The program kept at ``path``, or ``fn`` traced and kept there: a jitted call of it on
    the flat arguments, and its output structure."""
    import jax

    try:
        serialized, out_tree = pickle.loads(path.read_bytes())
        exported = jax.export.deserialize(serialized)
    except Exception:  # absent or unreadable: trace it (again) and keep it
        box = {}

        def flat(*flat_args):
            out, box["out_tree"] = jax.tree.flatten(fn(*jax.tree.unflatten(in_tree, flat_args)))
            return out

        exported = jax.export.export(jax.jit(flat))(*leaves)
        out_tree = box["out_tree"]
        _write(path, pickle.dumps((exported.serialize(), out_tree)))
    # Compiled ahead, and the compiler's freed heap handed back before the program's first
    # results are allocated: a first run's peak is then the larger of the two, not their sum.
    compiled = jax.jit(exported.call).lower(*leaves).compile()
    release_freed_memory()
    return compiled, out_tree


def _write(path: Path, data: bytes) -> None:
    """Atomically (``replacing`` of ``gsp_jax.io._atomic``); a cache that cannot be written is only
    slower."""
    from ..io._atomic import replacing

    try:
        with replacing(path, binary=True) as f:
            f.write(data)
    except OSError:
        pass


# The command line's cache serves batching's program hook from the moment it is imported; it
# keeps nothing until `use_compile_cache` names a folder.
keep_programs_with(sys.modules[__name__])
