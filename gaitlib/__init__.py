"""gaitlib: gait libraries for underactuated bipedal robots, starting with Cassie.

The data flow is one way::

    model -> problem -> solution -> bezier fit -> library file -> runtime controller -> simulation

Sub-packages follow that order: :mod:`gaitlib.model`, :mod:`gaitlib.optimization`,
:mod:`gaitlib.bezier`, :mod:`gaitlib.alip`, :mod:`gaitlib.library`, :mod:`gaitlib.control`,
:mod:`gaitlib.sim`.
"""

from gaitlib.errors import GaitlibError

__version__ = "0.1.0"

__all__ = ["GaitlibError", "__version__"]
