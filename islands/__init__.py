"""The island model and the batch runner, installed as ``mintet.islands`` (see ARCHITECTURE.md)."""

# This folder sits at the repository's top level but is the package
# mintet.islands (pyproject.toml maps it).  An editable install puts the
# repository root on sys.path, where it would also import as a second,
# top-level "islands"; refuse that name so nothing comes to depend on it.
if __name__ != "mintet.islands":
    raise ImportError("the island model is the package mintet.islands; import it by that name")
