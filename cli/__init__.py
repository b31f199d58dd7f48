"""The ``mintet`` command (click), installed as ``mintet.cli`` (see ARCHITECTURE.md)."""

# The repository-root folder is the package mintet.cli (pyproject.toml maps it);
# refuse the top-level name an editable install's sys.path entry would also allow.
if __name__ != "mintet.cli":
    raise ImportError("the command line is the package mintet.cli; import it by that name")
