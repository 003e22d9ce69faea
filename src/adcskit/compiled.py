"""What the runs of one process reuse: the loop's jitted functions and compiled programs, the
ephemeris arrays they read, how XLA compiles them, and the folder that processes share them
through.

XLA's persistent compilation cache is on by default (``configure_persistent_cache``, called
before the first compilation of a process): compiled loop programs are kept in the user's cache
folder (``platformdirs``, e.g. ``~/.cache/adcskit/xla``), at most ``CACHE_MAX_BYTES`` of them
(the least recently used go first), so that a run of a scenario whose structure another run
of any process compiled loads its executable (the same bits) instead of compiling it.
``ADCSKIT_CACHE_DIR=path`` moves it, ``ADCSKIT_CACHE_DIR=off`` (or empty) turns it off; a
``JAX_COMPILATION_CACHE_DIR`` that the user set is used as it is, with JAX's own settings.
Concurrent processes are safe: with a size bound, JAX reads, writes and evicts the entries
under a file lock of the folder (``filelock``). An entry that cannot be read (truncated,
corrupt) is ignored: the program is compiled anew, the entry removed, and a warning says so.

The ephemeris arrays of a run are kept there too (``stored_arrays``, in its ``ephemeris``
subfolder, under a digest of the scenario's orbit, epoch, environment and span and of the
code and libraries that compute them): an edited scenario whose orbit did not change reads
them instead of computing them (about 2 s of cubesat-3u's two orbits).

A single run's loop program is kept there lowered too (``ProgramCache.compile`` with
``stored``, in its ``lowered`` subfolder: ``jax.export``'s StableHLO under a digest of the
program's pytree structure, shapes and dtypes, the code and the JAX version), so that a later
process skips tracing it (about 2 s of cubesat-3u) and hands XLA the same module, whose
executable the persistent cache then gives; an entry that cannot be read is traced anew.

``ProgramCache`` holds it all; ``adcskit.simulate`` uses one instance (``simulate.PROGRAMS``)
for every scenario it runs, so that the chunks of a campaign compile once, and the workers of
a campaign (``ProgramCache.share``) compile each program once and build a shared ephemeris
once between them. XLA's persistent compilation cache is configured here and nowhere else.
"""

import contextlib
import hashlib
import os
import pathlib
import pickle
import time
import warnings

import jax
import jax.numpy as jnp
import numpy as np

#: How XLA compiles a single run's loop on a CPU. Its fusion emitters (the default) generate
#: slower code for the loop's many small fused kernels than its elemental emitter; without the
#: YNNPACK library fusions a batch's small matrix products (the MEKF's 6x6) stay XLA loops;
#: vectors of two float64. Measured on a 2-core x86 machine: a 250-run B-dot batch 13.3 ->
#: 9.1 ms per run, a 250-run MEKF batch 91 -> 41-46 ms per run, a single run unchanged,
#: compilation 0.9 -> 0.7 s (MEKF 3.5 -> 2.0 s); results move by round-off (1e-11 relative
#: after 600 s of closed loop).
CPU_LOOP_OPTIONS = {"xla_cpu_use_fusion_emitters": False, "xla_cpu_prefer_vector_width": 128,
                    "xla_cpu_experimental_ynn_fusion_type": ""}

#: A batch's loop (vectorised along its runs) with the widest vectors, eight float64 where the
#: CPU has them (four on x86-64, whose instruction set adcskit caps at AVX; see BATCH_MULTIPLE):
#: on a 2-core AVX-512 x86 machine, a B-dot batch 9.6-10.1 -> 8.2-8.3 ms per run,
#: the ideal three-wheel pointing case 12.7 -> 10.5, its MEKF variant 30.0 -> 29.6. (A single
#: run gains nothing measurable from them and keeps its bits with ``CPU_LOOP_OPTIONS``.)
CPU_BATCH_OPTIONS = {**CPU_LOOP_OPTIONS, "xla_cpu_prefer_vector_width": 512}

#: A batch is run padded to a multiple of this many runs (copies of its last run, dropped
#: from the results): a vectorised loop whose length is not a multiple of its vectors leaves
#: the last runs to a scalar remainder, which rounds some operations differently, so that a
#: run's last bits would depend on the batch it runs in. Measured on the 23 presets with
#: dispersed initial rates: the runs of 15 depended on it (batches of 3, 9 and 16), of 5 with
#: two-float64 vectors in even batches, of none padded to multiples of 8 (8, 16, 24 runs).
#: What rounded differently were fused multiply-adds, which LLVM forms where the code it emits
#: puts a product next to its sum (differently in a vectorised loop, its remainder and an
#: unrolled one): on x86-64 ``adcskit/__init__`` turns them off (``xla_cpu_max_isa=AVX``), which
#: alone keeps a run's bits between batches of 8 and 16 (the MEKF's one-frame covariance moved
#: with them); the padding stays for the other CPUs.
BATCH_MULTIPLE = 8

#: The bound of the persistent compilation cache in the user's cache folder (JAX's
#: ``jax_compilation_cache_max_size``): a loop program takes 0.3-3 MB compressed.
CACHE_MAX_BYTES = 1 << 30

#: What ``ADCSKIT_CACHE_DIR`` may say to turn the persistent cache off.
CACHE_OFF = ("", "off", "0", "false", "no", "none")

#: the persistent cache of this process once configured: its folder, or None when off
_persistent: dict = {}
#: events of XLA's persistent cache seen by this process (cache hits)
_events = {"hits": 0}


def cache_folder() -> str | None:
    """The folder of the persistent compilation cache that ``ADCSKIT_CACHE_DIR`` asks for
    (``user_cache_dir("adcskit")/xla`` where unset), or None where it says off."""
    value = os.environ.get("ADCSKIT_CACHE_DIR")
    if value is None:
        import platformdirs

        return os.path.join(platformdirs.user_cache_dir("adcskit"), "xla")
    return None if value.strip().lower() in CACHE_OFF else os.path.expanduser(value)


def configure_persistent_cache() -> str | None:
    """Turn XLA's persistent compilation cache on for this process (once; before its first
    compilation): in ``cache_folder()``, bounded by ``CACHE_MAX_BYTES``; a cache folder the
    user gave JAX (``JAX_COMPILATION_CACHE_DIR`` or ``jax_compilation_cache_dir``) is kept with
    JAX's settings, unless ``ADCSKIT_CACHE_DIR`` is set. A folder that cannot be made or
    written is a warning, and the run goes on without the cache. Returns the folder in use
    (None: off)."""
    if "folder" in _persistent:
        return _persistent["folder"]
    given = jax.config.jax_compilation_cache_dir
    if given and "ADCSKIT_CACHE_DIR" not in os.environ:
        folder = given
    else:
        folder = cache_folder()
        if folder is not None:
            try:
                os.makedirs(folder, exist_ok=True)
                if not os.access(folder, os.W_OK | os.X_OK):
                    raise PermissionError("not writable")
            except OSError as exc:
                warnings.warn(f"the compilation cache folder {folder} is not usable "
                              f"({getattr(exc, 'strerror', None) or exc}); compiling without "
                              "it (ADCSKIT_CACHE_DIR=path moves it, =off turns it off)",
                              stacklevel=2)
                folder = None
        if folder is not None:
            jax.config.update("jax_compilation_cache_max_size", CACHE_MAX_BYTES)
        jax.config.update("jax_compilation_cache_dir", folder)
    if folder is not None:
        jax.monitoring.register_event_listener(_count_event)
    _persistent["folder"] = folder
    return folder


def _count_event(event: str, **_) -> None:
    if event == "/jax/compilation_cache/cache_hits":
        _events["hits"] += 1


def _keep_every_program():
    """XLA's persistent cache keeps a loop program however fast it compiled (JAX's default
    threshold, 1 s, applies to every other computation of the process): a context."""
    from jax._src import config

    state = getattr(config, "persistent_cache_min_compile_time_secs", None)
    return state(0.0) if callable(state) else contextlib.nullcontext()


def _forget_unreadable(folder: str, since: float) -> bool:
    """Remove the entries of ``folder`` read since ``since`` (time.time()): one of them could
    not be read, and JAX would not replace it (it keeps an existing entry). Whether any was
    (JAX marks a read with an ``-atime`` file where the cache has a size bound)."""
    removed = False
    with contextlib.suppress(OSError):
        for name in os.listdir(folder):
            if not name.endswith("-atime"):
                continue
            atime = os.path.join(folder, name)
            with contextlib.suppress(OSError):
                if os.stat(atime).st_mtime >= since:
                    os.remove(os.path.join(folder, name[: -len("-atime")] + "-cache"))
                    os.remove(atime)
                    removed = True
    return removed


#: the bound of the ephemeris arrays kept in the persistent cache's folder
ARRAYS_MAX_BYTES = CACHE_MAX_BYTES // 4

#: the digest of what computes stored arrays (``arrays_fingerprint``), once per process
_fingerprint: list = []


def arrays_fingerprint() -> str:
    """A digest of the code and data that compute the ephemeris arrays: adcskit's files and
    the versions of the libraries it computes them with."""
    if not _fingerprint:
        from importlib import metadata

        digest = hashlib.sha256()
        root = os.path.dirname(os.path.abspath(__file__))
        for folder, dirs, files in os.walk(root):
            dirs[:] = sorted(d for d in dirs if d != "__pycache__")
            for name in sorted(files):
                with open(os.path.join(folder, name), "rb") as f:
                    digest.update(name.encode() + f.read())
        for lib in ("numpy", "scipy", "pyerfa", "sgp4", "pymsis", "astropy-iers-data", "jax"):
            with contextlib.suppress(metadata.PackageNotFoundError):
                digest.update(f"{lib}={metadata.version(lib)}".encode())
        _fingerprint.append(digest.hexdigest())
    return _fingerprint[0]


def stored_arrays(key: str, build) -> dict:
    """``build()`` (a dict of numpy arrays), kept in the persistent cache's folder
    (``configure_persistent_cache``) under ``key`` and ``arrays_fingerprint``: read back by
    later processes, written atomically, the least recently used going first past
    ``ARRAYS_MAX_BYTES``; an entry that cannot be read is built and written anew. Without
    the cache, ``build()``."""
    folder = configure_persistent_cache()
    if folder is None:
        return build()
    folder = os.path.join(folder, "ephemeris")
    name = hashlib.sha256((key + arrays_fingerprint()).encode()).hexdigest() + ".npz"
    path = os.path.join(folder, name)
    with contextlib.suppress(Exception):  # none yet, or unreadable: built anew
        with np.load(path) as saved:
            arrays = {k: saved[k] for k in saved.files}
        os.utime(path)  # recently used: evicted last
        return arrays
    arrays = build()
    with contextlib.suppress(OSError):  # a full disk or a read-only folder: not kept
        _keep(path, lambda tmp: np.savez(tmp, **arrays), ARRAYS_MAX_BYTES)
    return arrays


#: what the name of a file being written holds (``_keep``), which ``_evict`` passes over
_WRITING = ".tmp."


def _keep(path: str, write, max_bytes: int | None = None) -> None:
    """Write ``path`` atomically: ``write(tmp)`` writes the file ``tmp`` beside it (its folder
    made if need be), named ``<path>.<pid>.tmp.<path's extension>`` (``np.savez`` keeps a name
    ending ``.npz``), which then replaces ``path``; a failed write raises, removes ``tmp`` and
    leaves ``path`` as it was. Then, with ``max_bytes``, ``_evict`` bounds the folder."""
    folder = os.path.dirname(path)
    os.makedirs(folder, exist_ok=True)
    tmp = f"{path}.{os.getpid()}{_WRITING}{os.path.splitext(path)[1].lstrip('.')}"
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(OSError):
            os.remove(tmp)
    if max_bytes is not None:
        _evict(folder, max_bytes)


def _evict(folder: str, max_bytes: int) -> None:
    """Remove the least recently used entries of ``folder`` until it holds ``max_bytes``; the
    files being written (``_keep``'s, of any process) are neither counted nor removed."""
    entries = []
    for entry in os.scandir(folder):
        if _WRITING in entry.name:
            continue
        with contextlib.suppress(OSError):
            st = entry.stat()
            entries.append((st.st_mtime, st.st_size, entry.path))
    total = sum(size for _, size, _ in entries)
    for _, size, path in sorted(entries):
        if total <= max_bytes:
            break
        with contextlib.suppress(OSError):
            os.remove(path)
            total -= size


#: the bound of the lowered programs kept in the persistent cache's folder (``stored_lowering``)
LOWERED_MAX_BYTES = CACHE_MAX_BYTES // 8


def _node_types(tree, found: set) -> set:
    """The classes of the custom nodes of a pytree structure."""
    data = tree.node_data()
    if data is not None:
        found.add(data[0])
    for child in tree.children():
        _node_types(child, found)
    return found


def lowering_key(name: str, tree, leaves) -> str | None:
    """The digest that a lowered program of ``name`` is kept under: its pytree structure with
    its static fields, its arguments' types (shape, dtype, weak type), adcskit's code
    (``arrays_fingerprint``), JAX's and jaxlib's versions and the backend; None where the
    structure names code outside adcskit (a user's component or controller, whose code no
    digest here covers) or prints unstably (an object's address)."""
    import jaxlib

    structure = str(tree)
    ours = all(t.__module__.split(".")[0] in ("adcskit", "builtins")
               for t in _node_types(tree, set()))
    if not ours or " at 0x" in structure:
        return None
    text = "|".join([name, structure, ";".join(str(jax.typeof(x)) for x in leaves),
                     arrays_fingerprint(), jax.__version__, jaxlib.__version__,
                     jax.default_backend(), str(jax.config.jax_enable_x64),
                     str(jax.config.jax_default_matmul_precision)])
    return hashlib.sha256(text.encode()).hexdigest()


def stored_lowering(fn, name: str, args: tuple):
    """(``flat``, ``out_tree``, stored): ``flat`` a jitted function of the leaves of ``args``
    that returns the leaves of ``fn(*args)`` (whose structure is ``out_tree``), lowered from
    the StableHLO kept in the persistent cache's folder (``jax.export``) where an entry of
    ``lowering_key`` is there, traced and kept there otherwise; ``stored`` says which. None
    where it cannot be kept (no persistent cache, ``lowering_key`` None, a program that
    ``jax.export`` refuses, such as one with host callbacks)."""
    folder = configure_persistent_cache()
    leaves, tree = jax.tree_util.tree_flatten(args)
    key = None if folder is None else lowering_key(name, tree, leaves)
    if key is None:
        return None
    from jax import export

    path = os.path.join(folder, "lowered", key + ".pickle")
    with contextlib.suppress(Exception):  # none yet, or unreadable (corrupt, stale): traced anew
        with open(path, "rb") as f:
            saved = pickle.load(f)
        exported = export.deserialize(bytearray(saved["exported"]))
        os.utime(path)  # recently used: evicted last
        return jax.jit(exported.call), saved["out_tree"], True
    out_trees = []

    def flat(*flat_args):
        out = fn(*jax.tree_util.tree_unflatten(tree, flat_args))
        out_leaves, out_tree = jax.tree_util.tree_flatten(out)
        out_trees.append(out_tree)
        return out_leaves

    try:
        exported = export.export(jax.jit(flat))(*leaves)
        blob = pickle.dumps({"exported": bytes(exported.serialize()), "out_tree": out_trees[0]})
    except Exception:  # noqa: BLE001  not exportable (host callbacks; no flatbuffers): traced
        return None
    with contextlib.suppress(OSError):  # a full disk or a read-only folder: not kept
        _keep(path, lambda tmp: pathlib.Path(tmp).write_bytes(blob), LOWERED_MAX_BYTES)
    return jax.jit(exported.call), out_trees[0], False


class _Unflattened:
    """A compiled program of flat leaves called with the pytrees it was made for."""

    def __init__(self, compiled, out_tree):
        self.compiled, self.out_tree = compiled, out_tree

    def __call__(self, *args):
        return jax.tree_util.tree_unflatten(self.out_tree,
                                            self.compiled(*jax.tree_util.tree_leaves(args)))


class ProgramCache:
    """One process's store of compiled loop programs and of the arrays they read.

    - ``function(make, *args)``: ``make(*args)`` (a jitted function) once per ``args``;
    - ``compile(fn, *args, batch=)``: ``fn`` compiled ahead of time with ``options(batch)``,
      once per structure, shapes and dtypes of ``args`` (kept in ``programs``);
    - ``arrays(key, build)``: ``build()`` (a dict of numpy arrays) kept for the last
      ``keep_arrays`` keys;
    - ``share(folder)``: the processes that share ``folder`` compile each program once and
      build shared arrays once between them (lock files and saved arrays in ``folder``);
    - ``padded(items)``: a batch's runs padded to the multiple its compiled loop runs
      bit for bit (``BATCH_MULTIPLE``).
    """

    keep_arrays = 4

    def __init__(self):
        self.folder: str | None = None  # set by share
        self.programs: dict = {}  # (function, tree, shapes and dtypes) -> compiled program
        self._functions: dict = {}
        self._arrays: dict = {}
        #: the last ``compile``'s seconds and where its program came from: "memory" (this
        #: process compiled it before), "hit" (XLA's persistent cache), "miss" (compiled;
        #: kept in the persistent cache) or "off" (compiled; no persistent cache)
        #: (and ``traced``: whether this process traced it, not a lowering it had kept)
        self.last_compile: dict = {"seconds": 0.0, "source": "memory", "traced": False}

    def forget(self) -> None:
        """Drop every program, function and array kept in this process (their memory comes
        back; the persistent cache on disk stays): for a long process that runs many unrelated
        scenarios, such as the test suite."""
        self.programs.clear()
        self._functions.clear()
        self._arrays.clear()

    def share(self, folder) -> None:
        """Let the processes that call this with the same ``folder`` (the workers of one
        campaign) compile each loop program once: XLA's persistent cache in ``folder``, and one
        compilation at a time across them (a lock file there), so that the second process to
        reach a program loads the first one's executable (bit for bit the same) instead of
        compiling it beside it. Lowering (tracing) still happens in each process. Arrays that
        ``arrays(..., share=True)`` keeps are built once between them too (saved in
        ``folder``). XLA's cache is a setting of the whole process: where the persistent cache
        is on (``configure_persistent_cache``), the processes share that one instead."""
        if configure_persistent_cache() is None:
            jax.config.update("jax_compilation_cache_dir", str(folder))
            _persistent["folder"] = str(folder)
        jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
        self.folder = str(folder)

    def function(self, make, *args):
        """``make(*args)``, made once per ``make`` and ``args``: one function object per
        signature, so that ``compile`` reuses its programs."""
        key = (make, args)
        if key not in self._functions:
            self._functions[key] = make(*args)
        return self._functions[key]

    def options(self, batch: bool) -> dict:
        """XLA's compiler options of the loop (``batch``: a batch's, vectorised along its
        runs): ``CPU_BATCH_OPTIONS`` or ``CPU_LOOP_OPTIONS`` on a CPU, none elsewhere."""
        if jax.default_backend() != "cpu":
            return {}
        return CPU_BATCH_OPTIONS if batch else CPU_LOOP_OPTIONS

    def compile(self, fn, *args, batch: bool = False, stored: str | None = None):
        """Ahead-of-time compilation of the jitted ``fn`` for these arguments (``batch``: a
        batch's loop), cached on the function and the arguments' structure, shapes and dtypes
        (campaign chunks compile once); ``last_compile`` says how long it took, where the
        program came from and whether it was traced. ``stored``, a name saying what ``fn``
        computes beyond its arguments (its closure's values): its lowering is kept in the
        persistent cache's folder under it (``stored_lowering``), so that another process
        compiles the same module untraced."""
        leaves, tree = jax.tree_util.tree_flatten(args)
        key = (fn, tree, tuple((jnp.shape(x), jnp.result_type(x)) for x in leaves))
        if key in self.programs:
            self.last_compile = {"seconds": 0.0, "source": "memory", "traced": False}
            return self.programs[key]
        t0, since = time.perf_counter(), time.time()
        folder = configure_persistent_cache()
        hits = _events["hits"]
        kept = None if stored is None else stored_lowering(fn, stored, args)
        lowered = fn.lower(*args) if kept is None else kept[0].lower(*leaves)
        with (self.holding("compile.lock"), warnings.catch_warnings(record=True) as caught,
              _keep_every_program()):
            warnings.simplefilter("always")
            program = lowered.compile(compiler_options=self.options(batch))
            self.programs[key] = program if kept is None else _Unflattened(program, kept[1])
        unreadable = [w for w in caught if "persistent compilation cache" in str(w.message)]
        for w in caught:
            if w not in unreadable:
                warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
        if unreadable:
            removed = folder is not None and _forget_unreadable(folder, since)
            warnings.warn(f"an unreadable entry of the compilation cache {folder} was ignored"
                          f"{' and removed' if removed else ''}; the program was compiled anew",
                          stacklevel=2)
        source = "off" if folder is None else "hit" if _events["hits"] > hits else "miss"
        self.last_compile = {"seconds": time.perf_counter() - t0, "source": source,
                             "traced": kept is None or not kept[2]}
        return self.programs[key]

    def padded(self, items: list) -> list:
        """``items`` with copies of its last to a multiple of ``BATCH_MULTIPLE``."""
        return items + items[-1:] * (-len(items) % BATCH_MULTIPLE)

    def arrays(self, key: tuple, build, share: bool = False, while_busy=None) -> dict:
        """``build()`` (a dict of numpy arrays), kept for the last ``keep_arrays`` keys (the
        oldest goes first); with ``share``, built once across the processes of ``share``'s
        folder (see ``shared_arrays``, under ``repr(key)``)."""
        if key not in self._arrays:
            if len(self._arrays) >= self.keep_arrays:
                self._arrays.pop(next(iter(self._arrays)))
            def stored():
                return stored_arrays(repr(key), build)

            self._arrays[key] = (self.shared_arrays(repr(key), stored, while_busy) if share
                                 else stored())
        return self._arrays[key]

    def shared_arrays(self, key: str, build, while_busy=None) -> dict:
        """``build()`` (a dict of numpy arrays) once across the processes of ``share``'s
        folder: the first to need ``key`` builds and saves it in the folder, the others load
        it (the same bits; ``while_busy()`` first if one is building it); without the folder,
        ``build()``."""
        if self.folder is None:
            return build()
        path = os.path.join(self.folder, f"arrays-{hashlib.sha256(key.encode()).hexdigest()}.npz")
        with self.holding("arrays.lock", while_busy):
            if os.path.exists(path):
                with np.load(path) as saved:
                    return {k: saved[k] for k in saved.files}
            arrays = build()
            _keep(path, lambda tmp: np.savez(tmp, **arrays))
            return arrays

    @contextlib.contextmanager
    def holding(self, lock_name: str, while_busy=None):
        """Hold the lock file ``lock_name`` of ``share``'s folder, if it was called (one
        process at a time across the folder's processes); ``while_busy()`` is called before
        waiting for it if another process holds it."""
        if self.folder is None:
            yield
            return
        import fcntl

        with open(os.path.join(self.folder, lock_name), "a") as f:
            try:
                fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                if while_busy is not None:
                    while_busy()
                fcntl.flock(f, fcntl.LOCK_EX)
            try:
                yield
            finally:
                fcntl.flock(f, fcntl.LOCK_UN)
