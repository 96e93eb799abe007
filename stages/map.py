"""grasp-map: not built yet; the command exists so that scripts and docs can name it."""

from stages.common import not_built_app

app = not_built_app("map", "Map stage: synergies and postures onto robot hands")


def main() -> None:
    app()
