"""The hook through which an application keeps traced programs across runs.

The library never keeps programs on disk itself; the command line does (its compile cache)
and installs itself here with `keep_programs_with`. Batching and the paper's example ask
this hook, so they depend on no layer above them.
"""

_cache = None


def keep_programs_with(cache) -> None:
    """Install ``cache``: an object with ``keeping_programs() -> bool``, ``stable_name(fn) ->
    str | None`` and ``cached_call(name, fn, *args, static=())``; None uninstalls."""
    global _cache
    _cache = cache


def keeping_programs() -> bool:
    """Whether an installed cache keeps traced programs now."""
    return _cache is not None and _cache.keeping_programs()


def stable_name(fn) -> str | None:
    """The installed cache's name for ``fn``'s program, or None (no cache, or no stable name)."""
    return None if _cache is None else _cache.stable_name(fn)


def call_program(name: str, fn, *args, static=()):
    """``fn(*args)`` compiled, through the installed cache where there is one (which traces it
    at most once per installation), else ``jax.jit(fn)(*args)``."""
    if _cache is None:
        import jax

        return jax.jit(fn)(*args)
    return _cache.cached_call(name, fn, *args, static=static)
