"""The package version, in a module of its own so that any module can name it without importing the package's
public face (``cdprlab/__init__.py`` names the simulation and would tie io and the reports to it)."""

__version__ = "0.1.0"
