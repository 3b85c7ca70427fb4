"""Marker module of the ascento_models package (robot twin and shipped actors).

Locate files through ``ascento_core.paths.models_dir()``.
"""
