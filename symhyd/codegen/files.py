"""All files of ``generated/``, as text, and writing them deterministically."""

from __future__ import annotations

from pathlib import Path

from symhyd.codegen.build import CFLAGS, LDLIBS, SHARED_FLAGS
from symhyd.codegen.c_backend import C_HEADER_NAME, C_PREFIX, C_SOURCE_NAME, c_sources
from symhyd.codegen.headers import GENERATOR_COMMAND, file_header
from symhyd.codegen.numpy_backend import NUMPY_MODULE_NAME, numpy_module_source
from symhyd.codegen.sources import codegen_specs, source_hash

__all__ = ["generated_files", "write_generated"]


def _package_init(h: str) -> str:
    return file_header(
        "#", h, "symhyd.codegen.files", "Marks generated/ as the Python package `generated`."
    ) + (
        '"""Code generated from the symhyd model by `symhyd codegen`.\n\n'
        f"- ``generated.{NUMPY_MODULE_NAME[:-3]}``: pure-numpy functions; needs only numpy.\n"
        f"- ``{C_SOURCE_NAME}``, ``{C_HEADER_NAME}``: C library by casadi; build it with\n"
        f"  ``make -C generated`` (gives lib{C_PREFIX}.so) or ``{GENERATOR_COMMAND} --build``.\n"
        '"""\n'
    )


def _makefile(h: str) -> str:
    lib = f"lib{C_PREFIX}.so"
    return file_header(
        "#",
        h,
        "symhyd.codegen.files",
        f"Builds {lib} from {C_SOURCE_NAME} with the system C compiler.",
    ) + (
        "CC ?= cc\n"
        f"CFLAGS ?= {' '.join(CFLAGS)}\n"
        f"LDLIBS = {' '.join(LDLIBS)}\n\n"
        f"all: {lib}\n\n"
        f"{lib}: {C_SOURCE_NAME} {C_HEADER_NAME}\n"
        f"\t$(CC) $(CFLAGS) {' '.join(SHARED_FLAGS)} -o $@ {C_SOURCE_NAME} $(LDLIBS)\n\n"
        "clean:\n"
        f"\trm -f {lib}\n\n"
        ".PHONY: all clean\n"
    )


def generated_files() -> dict[str, str]:
    """Return every generated file as ``{file name: text}``, sorted by name.

    The texts hold no timestamps or paths, so two calls (in two processes) give
    identical text.
    """
    specs = codegen_specs()
    h = source_hash()
    files = {
        "__init__.py": _package_init(h),
        "Makefile": _makefile(h),
        NUMPY_MODULE_NAME: numpy_module_source(specs, h),
    }
    files.update(c_sources(specs, h))
    return dict(sorted(files.items()))


def write_generated(out_dir: Path) -> dict[str, bool]:
    """Write the generated files into ``out_dir``.

    Files whose bytes are already right are not touched (their mtime stays, so
    ``make`` does not rebuild).

    Parameters
    ----------
    out_dir : Path
        Target folder; created if missing.

    Returns
    -------
    dict of str to bool
        File name -> True if it was (re)written, False if it was already up to date.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    changed = {}
    for name, text in generated_files().items():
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
