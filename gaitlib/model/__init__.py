"""The Cassie description turned into Pinocchio models and named CasADi functions.

The only place in gaitlib that builds symbolic dynamics. :class:`SymbolicModel` (and with it
CasADi) is imported lazily, so that the runtime controller, which needs only the Pinocchio
model, does not load CasADi.
"""

from gaitlib.model.cassie import CassieModel, load_cassie, standing_configuration

__all__ = ["CassieModel", "SymbolicModel", "load_cassie", "standing_configuration"]


def __getattr__(name: str):
    if name == "SymbolicModel":
        from gaitlib.model.symbolic import SymbolicModel

        return SymbolicModel
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
