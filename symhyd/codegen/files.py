"""All generated files of a model, as text, and writing them deterministically."""

from __future__ import annotations

from pathlib import Path

from symhyd.codegen.c_backend import c_sources
from symhyd.codegen.headers import GENERATOR_COMMAND, file_header
from symhyd.codegen.numpy_backend import numpy_module_name, numpy_module_source
from symhyd.codegen.sources import as_model, c_prefix, codegen_specs, source_hash, source_lines
from symhyd.toolchain import CFLAGS, LDLIBS, SHARED_FLAGS

__all__ = ["generated_files", "write_generated", "generate_code"]


def _package_init(model, h: str) -> str:
    prefix = c_prefix(model)
    return file_header(
        "#", h, "symhyd.codegen.files", "Makes this folder a Python package.", source_lines(model)
    ) + (
        f'"""Code generated from the symhyd model {model.name!r} by `{GENERATOR_COMMAND}`.\n\n'
        f"- ``{numpy_module_name(model)[:-3]}``: pure-numpy functions; needs only numpy.\n"
        f"- ``{prefix}.c``, ``{prefix}.h``: C library by casadi; build it with\n"
        f"  ``make`` here (gives lib{prefix}.so) or ``{GENERATOR_COMMAND} --build``.\n"
        '"""\n'
    )


def _makefile(model, h: str) -> str:
    prefix = c_prefix(model)
    lib = f"lib{prefix}.so"
    return file_header(
        "#",
        h,
        "symhyd.codegen.files",
        f"Builds {lib} from {prefix}.c with the system C compiler.",
        source_lines(model),
    ) + (
        "CC ?= cc\n"
        f"CFLAGS ?= {' '.join(CFLAGS)}\n"
        f"LDLIBS = {' '.join(LDLIBS)}\n\n"
        f"all: {lib}\n\n"
        f"{lib}: {prefix}.c {prefix}.h\n"
        f"\t$(CC) $(CFLAGS) {' '.join(SHARED_FLAGS)} -o $@ {prefix}.c $(LDLIBS)\n\n"
        "clean:\n"
        f"\trm -f {lib}\n\n"
        ".PHONY: all clean\n"
    )


def generated_files(model=None) -> dict[str, str]:
    """Return every generated file of a model as ``{file name: text}``, sorted by name.

    ``model`` defaults to the library cylinder (``generated/``: hydcyl.*). The texts hold
    no timestamps or paths, so two calls (in two processes) give identical text.
    """
    model = as_model(model)
    specs = codegen_specs(model)
    h = source_hash(model)
    files = {
        "__init__.py": _package_init(model, h),
        "Makefile": _makefile(model, h),
        numpy_module_name(model): numpy_module_source(model, specs, h),
    }
    files.update(c_sources(model, specs, h))
    return dict(sorted(files.items()))


def write_generated(out_dir: Path, model=None) -> dict[str, bool]:
    """Write a model's generated files into ``out_dir`` (default model: the cylinder).

    Files whose bytes are already right are not touched (their mtime stays, so
    ``make`` does not rebuild).

    Returns
    -------
    dict of str to bool
        File name -> True if it was (re)written, False if it was already up to date.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    changed = {}
    for name, text in generated_files(model).items():
        path = out_dir / name
        data = text.encode("utf-8")
        if path.is_file() and path.read_bytes() == data:
            changed[name] = False
            continue
        tmp = path.with_name(f".{name}.tmp")
        tmp.write_bytes(data)
        tmp.replace(path)
        changed[name] = True
    return changed


def generate_code(model, directory) -> dict[str, bool]:
    """Generate C (casadi) and a numpy module for any model into ``directory``.

    Writes ``<prefix>.c``, ``<prefix>.h`` (include guard, argument layout and sparsity
    documented), ``<prefix>_numpy.py`` (``rhs(x, u, theta)`` and the rest, numpy only),
    a ``Makefile`` and ``__init__.py``; ``<prefix>`` is the model's name (the library
    cylinder: ``hydcyl``).

    Parameters
    ----------
    model : PortHamiltonianModel or None
        The model (None: the library cylinder).
    directory : path
        Target folder; created if missing.

    Returns
    -------
    dict of str to bool
        File name -> True if it was (re)written.
    """
    return write_generated(Path(directory), model)
