"""Synergies: PCA, ICA, NMF, sparse NMF, k-means, temporal SVD, multimodal decomposition (seeds 001-003)."""
