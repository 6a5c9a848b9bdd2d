"""Finding studies: by name in the registry, from a user's file, or for the results folder of
a run.

A study's *reference* is ``"module:ATTRIBUTE"`` or ``"/path/to/file.py:ATTRIBUTE"``; a run
records it in its archive. The built-in studies are a registry: the entry-point group
:data:`GROUP` (``cedo.studies``), where cedo's ``pyproject.toml`` declares its own
(``workstation = "studies.workstation:STUDY"``, ...) and any installed package may add more.
moo never imports the ``studies`` package by name: the registry's references say what to load.

A results folder is data: the reference it records is a hint, never code to run, because a
folder may come from anyone. :func:`study_for_folder` loads the study a command names
(``--study``), or else a built-in study the archive names (a reference of the registry, whose
module is installed code and not inside the folder); any other reference is only quoted in
the message that asks for ``--study``.
"""

from __future__ import annotations

import dataclasses
import importlib
import importlib.util
import sys
import traceback
from pathlib import Path

from kinematics.errors import InputError, fail

from ..definition import check_same_definition
from ..design_scene import check_targets
from ..folder import check_folder
from ..study import Study
from .archive import ARCHIVE, read_snapshot
from .registry import GROUP, UNREGISTERED, builtin_references, module_file
from .schema import check_meta

# the registry's names (.registry, read without importing any study) are offered here as before
__all__ = ["ARCHIVE", "GROUP", "UNREGISTERED", "study_reference", "load_study", "builtin_references", "builtin_studies",
           "resolve_study", "folder_meta", "module_file", "builtin_reference", "study_for_folder"]

# --------------------------------------------------------------------------- the study's address
def study_reference(study: Study) -> str | None:
    """"module:attribute" (or "path.py:attribute") that loads this study again, if findable."""
    module_name = getattr(study.build_scene, "__module__", None)
    module = sys.modules.get(module_name) if module_name else None
    if module is None:
        return None
    for attr, value in vars(module).items():
        if value is study:
            if module_name == "__main__":
                spec = getattr(module, "__spec__", None)
                if spec is not None and spec.name:
                    return f"{spec.name}:{attr}"
                path = getattr(module, "__file__", None)
                return f"{Path(path).resolve()}:{attr}" if path else None
            return f"{module_name}:{attr}"
    return None


def load_study(reference: str) -> Study:
    """The Study at "module:attribute" or "path/to/file.py:attribute" (attribute default STUDY)."""
    if ":" in reference and not reference.endswith(".py"):
        target, attr = reference.rsplit(":", 1)
    else:
        target, attr = reference, "STUDY"
    try:
        if target.endswith(".py"):
            path = Path(target)
            if not path.is_file():
                raise fail("study file", str(path), "no such file")
            # by its absolute path: its __file__ places its relative mesh paths, on workers too
            spec = importlib.util.spec_from_file_location(f"cedo_user_study_{abs(hash(str(path.resolve())))}",
                                                          path.resolve())
            module = importlib.util.module_from_spec(spec)
            sys.modules[spec.name] = module          # so its functions pickle to workers
            spec.loader.exec_module(module)
        else:
            module = importlib.import_module(target)
    except InputError:
        raise
    except ImportError as exc:
        raise fail("study", reference, f"cannot be imported ({exc})") from None
    except SystemExit as exc:          # sys.exit() in the study's code: not a study, and not the end of cedo
        raise fail("study", reference, f"called sys.exit({exc.code!r}) while loading: a study file defines "
                                       "STUDY and runs nothing on import (put a script under "
                                       "if __name__ == '__main__':)") from None
    except Exception as exc:
        raise _loading_error(reference, target, exc) from None
    study = getattr(module, attr, None)
    if not isinstance(study, Study):
        raise fail("study", reference, f"does not define a moo.study.Study named {attr}")
    check_targets(study)
    return _portable(study) if target.endswith(".py") else study


def _loading_error(reference: str, target: str, exc: BaseException) -> InputError:
    """The one-line InputError for an exception the study's code raised while it loaded: it
    names the study file's line where it can; the full traceback rides along as ``.traceback``
    (``--debug`` prints it), since ``from None`` drops the original."""
    where = ""
    frames = traceback.extract_tb(exc.__traceback__)
    if target.endswith(".py"):
        mine = [f for f in frames if Path(f.filename).resolve() == Path(target).resolve()]
        if mine:
            where = f" at line {mine[-1].lineno}"
        elif isinstance(exc, SyntaxError) and exc.lineno:
            where = f" at line {exc.lineno}"
    elif frames:
        where = f" at {Path(frames[-1].filename).name}:{frames[-1].lineno}"
    err = fail("study", reference, f"raised {type(exc).__name__} while loading{where}: {exc}")
    err.traceback = "".join(traceback.format_exception(type(exc), exc, exc.__traceback__))
    return err


def _study_from_fields(blob: bytes) -> Study:
    import cloudpickle

    return Study(**cloudpickle.loads(blob))


def _portable(study: Study) -> Study:
    """The study of a user's file, made to travel to workers (loky processes, dask workers).

    The file was loaded as a module that exists only in this process, so its functions cannot
    be pickled by reference (and dask tries plain pickle first). The returned Study pickles as
    the cloudpickle bytes of its fields, the file's module by value, and unpickles as a plain
    Study."""
    import cloudpickle

    name = getattr(study.build_scene, "__module__", None)
    if name not in sys.modules or name == "__main__":    # __main__ already goes by value
        return study
    cloudpickle.register_pickle_by_value(sys.modules[name])

    class FileStudy(Study):
        def __reduce__(self):
            fields = {f.name: getattr(self, f.name) for f in dataclasses.fields(Study)}
            return _study_from_fields, (cloudpickle.dumps(fields),)

    return FileStudy(**{f.name: getattr(study, f.name) for f in dataclasses.fields(Study)})


# --------------------------------------------------------------------------- by name
def builtin_studies() -> dict[str, Study]:
    """The built-in studies: {name: Study} of every reference of the registry."""
    return {name: load_study(ref) for name, ref in builtin_references().items()}


def resolve_study(spec: str) -> tuple[Study, str]:
    """The Study named on the command line and the reference that loads it again.

    ``spec`` is a built-in study's name (a name of the registry, :data:`GROUP`), the path of a
    Python file defining ``STUDY`` (``file.py`` or ``file.py:ATTRIBUTE``), or ``module:ATTRIBUTE``.

    Returns
    -------
    (Study, str) : the study and its reference ("module:ATTR" or "/abs/file.py:ATTR")
    """
    file_part, _, attr = spec.partition(":") if ".py:" in spec else (spec, "", "")
    if file_part.endswith(".py"):
        path = Path(file_part)
        if not path.is_file():
            raise fail("study file", file_part, "no such file")
        ref = f"{path.resolve()}:{attr or 'STUDY'}"
        return load_study(ref), ref
    registry = builtin_references()
    if spec.isidentifier() and spec in registry:
        return load_study(registry[spec]), registry[spec]
    if ":" in spec:
        return load_study(spec), spec
    if not registry:
        raise fail("study", spec, UNREGISTERED)
    raise fail("study", spec, f"not a built-in study (a registered STUDY, one of: {', '.join(registry)}; see "
                              "'cedo list') nor a .py file")


# --------------------------------------------------------------------------- for a results folder
def folder_meta(out: str | Path) -> dict:
    """The archive's meta of a results folder (read-only), checked to describe a run."""
    out = Path(out)
    if not out.is_dir():
        raise fail("results folder", str(out), "no such folder")
    if not (out / ARCHIVE).is_file():
        raise fail("results folder", str(out), f"holds no {ARCHIVE} (not a cedo run)")
    check_folder(out)
    meta = check_meta(read_snapshot(out / ARCHIVE, rows=False).meta, out)
    config = meta.get("config") or {}
    if "seed" not in meta or "pop_size" not in config or "n_gen" not in config:
        raise fail("results folder", str(out), "its archive does not say which study it ran, and how")
    return meta


def builtin_reference(ref: object, folder: Path) -> bool:
    """Whether a recorded reference names a built-in study: a reference of the registry
    (:data:`GROUP`) whose module is a file that does not lie inside ``folder``.

    Checked without importing anything."""
    if not isinstance(ref, str) or ref.count(":") != 1 or ref not in builtin_references().values():
        return False
    where = module_file(ref.split(":")[0])
    return where is not None and folder.resolve() not in where.parents


def _hint(ref: object) -> str:
    """What to give --study for a recorded reference."""
    if not isinstance(ref, str) or not ref:
        return "FILE_OR_NAME"
    if ".py:" in ref:
        path, attr = ref.rsplit(":", 1)
        return path if attr == "STUDY" else ref
    return ref


def study_for_folder(out: str | Path, study: Study | str | None = None, *,
                     purpose: str = "resume") -> tuple[Study, str | None, dict]:
    """The study to continue or re-plan a results folder with, its reference, and the meta.

    Parameters
    ----------
    out : the results folder
    study : the study the user names: a Study, or a spec as ``cedo run`` takes (a built-in
        name, ``file.py[:ATTR]``, ``module:ATTR``); None loads the built-in study the archive
        names, and nothing else
    purpose : what needs the code, for the messages ("resume", "redraw the design pictures")

    The study must have the definition the run recorded (``moo.definition``), else an
    InputError names what changed.
    """
    out = Path(out)
    meta = folder_meta(out)
    recorded = (meta.get("config") or {}).get("study_ref")
    if isinstance(study, Study):
        ref = study_reference(study) or recorded
    elif isinstance(study, str):
        study, ref = resolve_study(study)
    elif study is None:
        if not builtin_reference(recorded, out):
            used = f" (the run used {recorded})" if recorded else ""
            raise InputError(f"{purpose} needs the study's code: give --study {_hint(recorded)}{used}; cedo does "
                             "not run code that a results folder names")
        ref = recorded
        study = load_study(ref)
    else:
        raise fail("study", study, "expected a moo.study.Study, a study name or a .py file")
    check_same_definition(meta.get("definition"), study, purpose, out)
    return study, ref, meta
