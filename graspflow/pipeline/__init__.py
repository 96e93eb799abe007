"""Deciding which stages must run, DVC-style, from the provenance their artifacts carry."""
