"""The package's surface: every name documented and typed, long calls release
the GIL."""

from __future__ import annotations

import inspect
import pathlib
import threading
import time

import vservo as vs
from conftest import SCENARIOS


def public_members(obj):
    for name, member in inspect.getmembers(obj):
        if not name.startswith("_"):
            yield name, member


def test_every_name_has_a_docstring():
    missing = []
    for name in vs.__all__:
        obj = getattr(vs, name)
        if name in ("SCHEMES", "__version__"):
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            for m, member in public_members(obj):
                if not (getattr(member, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{m}")
    assert not missing, missing


#: the names vservo defines in Python (__init__.py, _errors.py), which mypy
#: reads as they are; the others come from the native module and its stub
PYTHON_NAMES = ("Error", "InvalidValueError", "NotFoundError", "ShapeError", "SCHEMES", "plots")


def test_every_name_is_in_the_stubs():
    stubs = (pathlib.Path(vs.__file__).parent / "_vservo.pyi").read_text()
    native = [n for n in vs.__all__ if n not in PYTHON_NAMES]
    absent = [n for n in native if n not in stubs]
    assert not absent, absent
    for name in native:
        obj = getattr(vs, name)
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            block = stubs[stubs.index(f"class {name}"):]
            block = block[: block.find("\nclass ", 1) if "\nclass " in block[1:] else len(block)]
            for m, _ in public_members(obj):
                assert m in block, f"{name}.{m} missing from the stubs"


def test_run_scenario_releases_the_gil():
    """While a scenario runs in a thread, the main thread keeps running Python."""
    ticks = 0
    done = threading.Event()

    def work():
        vs.run_scenario(SCENARIOS / "paper-b-fov-pose-correction.toml")
        done.set()

    t0 = time.perf_counter()
    thread = threading.Thread(target=work)
    thread.start()
    while not done.is_set():
        ticks += 1
        time.sleep(0.0005)
    thread.join()
    elapsed = time.perf_counter() - t0
    # with the GIL held for the whole run the loop could not turn at all while
    # it runs; released, it turns every ~0.5 ms (a loose bound: a loaded machine)
    assert ticks >= max(3, int(0.1 * elapsed / 0.0005)), (ticks, elapsed)
