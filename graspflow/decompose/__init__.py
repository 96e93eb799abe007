"""Synergies: PCA, ICA, NMF, sparse NMF, k-means, temporal SVD, multimodal decomposition (the contactpose,
kinaesthetic and multimodal papers)."""
