"""How the docs gallery runs the examples (``sphinx_gallery_conf`` in conf.py).

An example with an ``--out`` option is run with ``--out docs/_build/examples_output/NAME`` (sphinx-gallery
runs each script from the examples folder, which it must not litter), and the figures it writes there
are the figures of its page: the examples draw with ``contactopt.plotting``, whose figures are
pyplot-free, so the gallery shows the files the script saved rather than scraping pyplot. These are
functions of an importable module, not of conf.py, so that Sphinx can pickle its configuration.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Any

OUTPUT = Path(__file__).resolve().parent.parent / "_build" / "examples_output"
IMAGE_SUFFIXES = (".png", ".svg")


def _out_dir(src_file: str | Path) -> Path:
    return OUTPUT / Path(src_file).stem


def example_argv(gallery_conf: dict[str, Any], script_vars: dict[str, Any]) -> list[str]:
    """``["--out", DIR]`` for a script that takes ``--out`` (DIR emptied first), else no arguments."""
    src = Path(script_vars["src_file"])
    if '"--out"' not in src.read_text():
        return []
    out = _out_dir(src)
    shutil.rmtree(out, ignore_errors=True)
    out.mkdir(parents=True)
    # relative to the script's folder, where sphinx-gallery runs it: the pages show no machine's paths
    return ["--out", os.path.relpath(out, src.parent)]


def saved_figures(block: Any, block_vars: dict[str, Any], gallery_conf: dict[str, Any]) -> str:
    """Image scraper: the images the example wrote to its ``--out`` folder, in the order written."""
    from sphinx_gallery.scrapers import figure_rst

    out = _out_dir(block_vars["src_file"])
    seen: set[str] = block_vars.setdefault("contactopt_seen", set())
    new = sorted((p for p in out.glob("*") if p.suffix in IMAGE_SUFFIXES and p.name not in seen),
                 key=lambda p: p.stat().st_mtime_ns) if out.is_dir() else []
    paths = []
    for src, dest in zip(new, block_vars["image_path_iterator"]):
        dest = Path(dest).with_suffix(src.suffix)
        shutil.copyfile(src, dest)
        seen.add(src.name)
        paths.append(str(dest))
    return figure_rst(paths, gallery_conf["src_dir"])


class TasksThenFigures:
    """Gallery order: the task examples by file name, then the paper's figure scripts (``fig*.py``)."""

    def __init__(self, src_dir: str) -> None:
        self.src_dir = src_dir

    def __repr__(self) -> str:
        return "TasksThenFigures"

    def __call__(self, filename: str) -> tuple[bool, str]:
        name = Path(filename).name
        return name.startswith("fig"), name
