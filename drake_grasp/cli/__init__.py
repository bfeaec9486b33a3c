"""The ``drake-grasp`` command line (contract: ``shared/CONTRACT.md``)."""
