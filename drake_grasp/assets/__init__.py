"""Generators for the SDFormat models and textures committed under ``sdf/``.

The files in ``sdf/`` are build products of this package: edit the generator, then run
``python -m drake_grasp.assets`` and commit the result. A test checks the two agree.
"""
