"""Errors about the environment a command runs in (not about its parameters).

:class:`EnvironmentProblem` covers a results store that cannot be created or written and a Dask
scheduler that cannot be reached. The CLI turns it, like
:class:`sheardiff.params.ParameterError`, into one line on stderr and exit status 2. It is an
``OSError`` so that library callers catching ``OSError`` keep working. No heavy imports here:
the CLI imports this module on every start.
"""
from __future__ import annotations


class EnvironmentProblem(OSError):
    """The store directory or the Dask scheduler is unusable; the message says which and why."""


class StoreError(EnvironmentProblem):
    """A results store cannot be created, read or written (path, reason in the message)."""


class SchedulerError(EnvironmentProblem):
    """A Dask scheduler address cannot be reached (address, timeout, reason in the message)."""


__all__ = ["EnvironmentProblem", "StoreError", "SchedulerError"]
