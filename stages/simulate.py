"""grasp-simulate: not built yet; the command exists so that scripts and docs can name it."""

from stages.common import not_built_app

app = not_built_app("simulate", "Simulate stage: MuJoCo grasps and grades")


def main() -> None:
    app()
