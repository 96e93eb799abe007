"""grasp-fit: not built yet; the command exists so that scripts and docs can name it."""

from stages.common import not_built_app

app = not_built_app(
    "fit", "Fit stage: hand kinematic models, subject calibration, EKF with soft-tissue-artifact compensation"
)


def main() -> None:
    app()
