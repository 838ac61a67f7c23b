"""Which code a cached result depends on: one digest of a list of source files, the one every cache key
uses (solved baselines, identification databases, study stages).

Each core package declares the modules that take part in none of its results in its __init__
(OUTSIDE_RESULTS: the ROS adapter, the standalone driver, plots); `package_sources` lists the rest.
Files are named by their path inside their package (or their folder under the package.xml), not by
where the checkout lies, so two checkouts of the same code agree.
"""
import hashlib
from pathlib import Path


def package_sources(package, outside=None) -> list:
    """The Python sources of an imported package, less its OUTSIDE_RESULTS (paths relative to it)."""
    root = Path(package.__file__).resolve().parent
    skip = set(getattr(package, "OUTSIDE_RESULTS", ()) if outside is None else outside)
    return sorted(p for p in root.rglob("*.py")
                  if "__pycache__" not in p.parts and p.relative_to(root).as_posix() not in skip)


def _name(path: Path) -> str:
    """`pkg/sub/module.py` for a file of a Python package; `ros_pkg/dir/file` under a package.xml."""
    path = path.resolve()
    top = path.parent
    while (top.parent / "__init__.py").is_file():
        top = top.parent
    if (top / "__init__.py").is_file():
        return path.relative_to(top.parent).as_posix()
    for parent in path.parents:
        if (parent / "package.xml").is_file():
            return path.relative_to(parent.parent).as_posix()
    return path.name


def source_digest(files) -> str:
    """sha256 (16 hex) of the files' names and contents, in name order."""
    h = hashlib.sha256()
    for name, path in sorted((_name(Path(f)), Path(f)) for f in files):
        h.update(name.encode() + b"\0")
        h.update(path.read_bytes())
    return h.hexdigest()[:16]
