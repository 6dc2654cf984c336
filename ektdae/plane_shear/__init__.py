"""Steady plane shear between two walls without gravity: the second geometry (docs/validation.md)."""
