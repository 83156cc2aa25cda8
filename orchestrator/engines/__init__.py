"""Evaluation engines behind one interface (serial, process pool, Dask) and one factory."""

from .base import Engine
from .factory import DEFAULT_ENGINE, KINDS, EngineChoice, make_engine, open_engine

__all__ = ["DEFAULT_ENGINE", "KINDS", "Engine", "EngineChoice", "make_engine", "open_engine"]
