"""The command line's persistent compilation cache: JAX writes each compiled program to a
folder and reads it back in the next run, so a command compiles its programs once per
installation rather than once per run.

Only the ``gsp-jax`` command turns it on (an application may set JAX's configuration; the
library never does). Where: ``--cache-dir DIR``, else the environment variable
:data:`CACHE_ENV`, else the user's cache folder (:func:`default_cache_dir`); ``--no-cache`` or
an empty :data:`CACHE_ENV` turns it off. A cache already configured for JAX itself
(``JAX_COMPILATION_CACHE_DIR``) is left as it is.
"""

import os
import sys
from pathlib import Path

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
    return folder
