"""grasp-decompose: not built yet; the command exists so that scripts and docs can name it."""

from stages.common import not_built_app

app = not_built_app(
    "decompose",
    "Decompose stage: PCA, ICA, NMF, sparse NMF (Hoyer), k-means, temporal SVD synergies, multimodal prediction",
)


def main() -> None:
    app()
