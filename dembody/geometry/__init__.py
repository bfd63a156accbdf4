"""Geometry: triangle meshes, primitives, rotations."""
