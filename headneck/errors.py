"""Exceptions of headneck. Every message is one line naming the file, element, field or time."""


class HeadneckError(Exception):
    """Base class of every error headneck raises on purpose."""


class ParameterError(HeadneckError):
    """A parameter file is missing, malformed or physically invalid."""


class SimulationError(HeadneckError):
    """The integration went non-finite or ran away (message names time and segment)."""


class ScenarioError(HeadneckError):
    """An unknown scenario, parameter or data folder, or malformed scenario data."""


class ResourceLimitError(HeadneckError):
    """A run would exceed a stated bound of headneck.mechanics.limits (steps, memory); nothing was run."""
