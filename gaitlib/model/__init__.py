"""The Cassie description turned into Pinocchio models and named CasADi functions.

The only place in gaitlib that builds symbolic dynamics.
"""

from gaitlib.model.cassie import CassieModel, load_cassie, standing_configuration
from gaitlib.model.symbolic import SymbolicModel

__all__ = ["CassieModel", "SymbolicModel", "load_cassie", "standing_configuration"]
