"""grasp-taxonomy: not built yet; the command exists so that scripts and docs can name it."""

from stages.common import not_built_app

app = not_built_app("taxonomy", "Taxonomy stage: Multiple Eigenspaces as a data-driven grasp taxonomy")


def main() -> None:
    app()
