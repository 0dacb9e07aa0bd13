"""The reference signals under a short name: ``spherectl.references`` is :mod:`spherectl.signals.references`.

Every name here (imported or looked up) is the object defined in :mod:`spherectl.signals.references`, so
``spherectl.references.circle is spherectl.signals.references.circle``; the module itself is a thin face
(a real module file, not an entry planted in ``sys.modules``).
"""
from .signals import references as _impl
from .signals.references import *  # noqa: F401,F403
from .signals.references import __all__  # noqa: F401


def __getattr__(name):
    # names outside __all__ (kernels' helpers, private constants) resolve to the one definition too
    return getattr(_impl, name)


def __dir__():
    return sorted(set(dir(_impl)) | set(globals()))
