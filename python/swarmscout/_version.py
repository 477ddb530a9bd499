"""The version of swarmscout (its own module, so that submodules need not import the package)."""

__version__ = "0.1.0"
