"""adcskit.compiled: what the runs of one process reuse (functions, programs, arrays)."""

import os
import pathlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from adcskit.compiled import BATCH_MULTIPLE, CPU_BATCH_OPTIONS, CPU_LOOP_OPTIONS, ProgramCache


def test_a_function_is_made_once_per_signature():
    programs = ProgramCache()
    made = []

    def make(n, axes=None):
        made.append((n, axes))
        return jax.jit(lambda x: x * n)

    first = programs.function(make, 2, None)
    assert programs.function(make, 2, None) is first
    assert programs.function(make, 3, None) is not first
    assert made == [(2, None), (3, None)]


def test_a_program_compiles_once_per_structure_shape_and_dtype():
    programs = ProgramCache()
    fn = jax.jit(lambda x, y: x + y)
    one = programs.compile(fn, jnp.ones(3), jnp.ones(3))
    assert programs.compile(fn, jnp.zeros(3), jnp.ones(3)) is one  # same shapes: reused
    assert programs.compile(fn, jnp.ones(4), jnp.ones(4)) is not one
    assert programs.compile(fn, jnp.ones(3, jnp.int32), jnp.ones(3)) is not one
    assert len(programs.programs) == 3
    np.testing.assert_array_equal(one(jnp.ones(3), jnp.ones(3)), 2.0)


def test_the_loop_options_on_a_cpu():
    programs = ProgramCache()
    if jax.default_backend() == "cpu":
        assert programs.options(False) is CPU_LOOP_OPTIONS
        assert programs.options(True) is CPU_BATCH_OPTIONS
        assert CPU_BATCH_OPTIONS["xla_cpu_prefer_vector_width"] == 512
        assert CPU_LOOP_OPTIONS["xla_cpu_prefer_vector_width"] == 128
    else:
        assert programs.options(False) == programs.options(True) == {}


def test_a_batch_is_padded_with_copies_of_its_last_run():
    programs = ProgramCache()
    assert programs.padded([1, 2, 3]) == [1, 2, 3] + [3] * (BATCH_MULTIPLE - 3)
    assert programs.padded(list(range(BATCH_MULTIPLE))) == list(range(BATCH_MULTIPLE))
    assert programs.padded([]) == []


def test_arrays_are_kept_for_the_last_keys_the_oldest_going_first():
    programs = ProgramCache()
    builds = []

    def build(k):
        builds.append(k)
        return {"x": np.full(2, float(k))}

    for k in range(programs.keep_arrays):
        programs.arrays(("key", k), lambda k=k: build(k))
    assert programs.arrays(("key", 0), lambda: build(0))["x"][0] == 0.0  # kept
    programs.arrays(("key", 9), lambda: build(9))  # the oldest (0) goes
    programs.arrays(("key", 1), lambda: build(1))  # kept
    programs.arrays(("key", 0), lambda: build(0))  # built again
    assert builds == [0, 1, 2, 3, 9, 0]


def test_without_a_shared_folder_nothing_is_written_or_locked(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    programs = ProgramCache()
    with programs.holding("compile.lock"):
        pass
    assert programs.arrays(("k",), lambda: {"x": np.ones(1)}, share=True)["x"][0] == 1.0
    assert list(tmp_path.iterdir()) == []


def test_shared_arrays_are_saved_once_in_the_folder(tmp_path):
    first, second = ProgramCache(), ProgramCache()  # two processes' caches, one folder
    first.folder = second.folder = str(tmp_path)
    built = first.arrays(("k", 1.0), lambda: {"x": np.arange(3.0)}, share=True)
    loaded = second.arrays(("k", 1.0), lambda: {"x": np.zeros(3)}, share=True)
    np.testing.assert_array_equal(loaded["x"], built["x"])
    assert len(list(tmp_path.glob("arrays-*.npz"))) == 1 and (tmp_path / "arrays.lock").exists()


def test_a_lowering_is_kept_under_its_structure_types_and_code_but_not_a_users():
    from adcskit._pytree import pytree_dataclass, static
    from adcskit.compiled import lowering_key

    def key(tree):
        leaves, structure = jax.tree_util.tree_flatten(tree)
        return lowering_key("f", structure, leaves)

    base = key(({"a": jnp.ones(3)}, 1.0))
    assert len(base) == 64 and key(({"a": jnp.zeros(3)}, 2.0)) == base  # values: the same
    assert key(({"a": jnp.ones(4)}, 1.0)) != base  # a shape
    assert key(({"a": jnp.ones(3, jnp.int32)}, 1.0)) != base  # a dtype
    assert key(({"a": jnp.ones(3)}, jnp.float64(1.0))) != base  # a weak type made strong
    assert key(({"b": jnp.ones(3)}, 1.0)) != base  # the structure

    @pytree_dataclass
    class Theirs:  # a user's component: its code is not in adcskit's digest
        gain: float
        kind: str = static("p")

    assert key((Theirs(1.0), 1.0)) is None


#: the files that stored_arrays and stored_lowering keep, each with a write of its kind
KINDS = [("ephemeris/a.npz", lambda tmp: np.savez(tmp, x=np.arange(3.0))),
         ("lowered/b.pickle", lambda tmp: pathlib.Path(tmp).write_bytes(b"x" * 100))]


@pytest.mark.parametrize(("name", "write"), KINDS)
def test_a_file_being_written_survives_an_eviction_over_the_bound(tmp_path, name, write):
    from adcskit.compiled import _evict, _keep

    path = tmp_path / name
    old = path.with_name("old" + path.suffix)
    old.parent.mkdir()
    old.write_bytes(b"y" * 100)
    seen = []

    def writing(tmp):
        write(tmp)
        _evict(str(path.parent), 0)  # another process's eviction, while this one writes
        seen.append(sorted(p.name for p in path.parent.iterdir()))

    _keep(str(path), writing)
    tmp = f"{path.name}.{os.getpid()}.tmp{path.suffix}"
    assert seen == [[tmp]]  # the old entry removed, the one being written kept
    assert sorted(p.name for p in path.parent.iterdir()) == [path.name]
    _keep(str(path), write, 0)  # its own eviction, past the bound: the entry goes too
    assert list(path.parent.iterdir()) == []


def half_then_full_disk(tmp, *_, **__):
    with open(tmp, "wb") as f:
        f.write(b"half")
    raise OSError(28, "No space left on device")


def test_a_failed_write_leaves_no_temporary_file_and_no_entry(tmp_path, monkeypatch):
    from adcskit import compiled

    monkeypatch.setitem(compiled._persistent, "folder", str(tmp_path))  # the cache on, here
    monkeypatch.setattr(np, "savez", half_then_full_disk)
    built = compiled.stored_arrays("k", lambda: {"x": np.arange(3.0)})
    np.testing.assert_array_equal(built["x"], np.arange(3.0))  # built, not kept
    monkeypatch.setattr(pathlib.Path, "write_bytes", half_then_full_disk)
    kept = compiled.stored_lowering(lambda a: {"y": 2.0 * a}, "double", (jnp.ones(3),))
    assert kept is not None and kept[2] is False  # traced, not kept
    np.testing.assert_array_equal(kept[0](jnp.ones(3))[0], 2.0 * np.ones(3))
    assert {p.name: list(p.iterdir()) for p in tmp_path.iterdir()} == {"ephemeris": [],
                                                                       "lowered": []}
    with pytest.raises(OSError, match="No space"):  # a shared folder's: the error stands
        compiled._keep(str(tmp_path / "arrays-k.npz"), half_then_full_disk)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ephemeris", "lowered"]
