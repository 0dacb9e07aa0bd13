"""The version of spherectl, in one place (pyproject.toml reads it; modules import it from here, never from the
package face, so that no module imports ``spherectl/__init__`` for it)."""
__version__ = "0.1.0"
